// Forced alignment for the `transcript` lip-sync source. pocketsphinx 0.8+5prealpha has no phone
// alignment call, so the transcript becomes a grammar: each phone is a one-phone word of a tiny
// dictionary, the JSGF rule lists them in the transcript's order with an optional silence between
// words, and the finite-state search's best path through the recording gives every phone's time.
// Pronunciations come from CMUdict (the model's own dictionary, first variant), and eSpeak NG's
// letter-to-sound fills in the words it lacks (names, numbers, new words).
#include <espeak-ng/speak_lib.h>
#include <pocketsphinx.h>

#include <algorithm>
#include <array>
#include <charconv>
#include <fstream>
#include <iostream>
#include <map>
#include <mutex>
#include <set>
#include <sstream>

#include "phones/decoder.hpp"
#include "promanim/error.hpp"
#include "promanim/phones.hpp"

namespace promanim {

namespace {

// Length of a valid UTF-8 sequence starting at s[i], or 0 (overlong forms, surrogates and values
// above U+10FFFF are invalid, as RFC 3629 says).
std::size_t utf8_length(const std::string& s, std::size_t i) {
    const auto b = [&](std::size_t k) { return static_cast<unsigned char>(s[k]); };
    const unsigned char c = b(i);
    if (c < 0x80) return 1;
    std::size_t n = c >= 0xF0 ? 4 : c >= 0xE0 ? 3 : c >= 0xC2 ? 2 : 0;
    if (n == 0 || c > 0xF4 || i + n > s.size()) return 0;
    for (std::size_t k = 1; k < n; ++k)
        if ((b(i + k) & 0xC0) != 0x80) return 0;
    if (c == 0xE0 && b(i + 1) < 0xA0) return 0;  // overlong
    if (c == 0xED && b(i + 1) >= 0xA0) return 0; // surrogate
    if (c == 0xF0 && b(i + 1) < 0x90) return 0;  // overlong
    if (c == 0xF4 && b(i + 1) >= 0x90) return 0; // above U+10FFFF
    return n;
}

// Words: runs of letters, digits, apostrophes and non-ASCII characters, ASCII lower-cased.
std::vector<std::string> split_words(const std::string& text) {
    std::vector<std::string> words;
    std::string word;
    for (const char ch : text) {
        const auto c = static_cast<unsigned char>(ch);
        if (std::isalnum(c) || c == '\'' || c >= 0x80) {
            word += static_cast<char>(std::tolower(c));
        } else if (!word.empty()) {
            words.push_back(word);
            word.clear();
        }
    }
    if (!word.empty()) words.push_back(word);
    // A word of apostrophes only ('' quotes) is punctuation.
    words.erase(std::remove_if(words.begin(), words.end(),
                               [](const std::string& w) { return w.find_first_not_of('\'') == std::string::npos; }),
                words.end());
    return words;
}

// CMUdict's pronunciations of `wanted` (first variant only: "word(2)" lines are alternatives).
std::map<std::string, std::vector<std::string>> lookup_cmudict(const std::filesystem::path& dict, const std::set<std::string>& wanted) {
    std::map<std::string, std::vector<std::string>> out;
    std::ifstream in(dict);
    if (!in) throw Error(ErrorKind::Dependency, dict.string() + ": cannot read the pronunciation dictionary (pocketsphinx-en-us)");
    for (std::string line; std::getline(in, line);) {
        const std::size_t space = line.find_first_of(" \t");
        if (space == std::string::npos) continue;
        const std::string word = line.substr(0, space);
        if (!wanted.count(word) || out.count(word)) continue;
        std::istringstream phones(line.substr(space));
        std::vector<std::string>& p = out[word];
        for (std::string ph; phones >> ph;) p.push_back(ph);
    }
    return out;
}

// eSpeak NG keeps one process-wide synthesiser: one caller at a time. It is initialised on first use
// and kept for the process: libespeak-ng 1.51 deadlocks in espeak_Terminate on a process's second
// initialise/terminate cycle (its fifo thread never answers), which hung every later transcript run of
// a process (the test binary's transcript fallback test waited forever, not minutes).
std::vector<std::vector<std::string>> espeak_pronounce(const std::vector<std::string>& words) {
    std::vector<std::vector<std::string>> out(words.size());
    if (words.empty()) return out;
    static std::mutex mutex;
    const std::lock_guard<std::mutex> lock(mutex);
    enum class State { Untried, Ready, NoSynthesiser, NoVoice };
    static State state = State::Untried;
    if (state == State::Untried) {
        if (espeak_Initialize(AUDIO_OUTPUT_SYNCHRONOUS, 0, nullptr, espeakINITIALIZE_DONT_EXIT) < 0) state = State::NoSynthesiser;
        else state = espeak_SetVoiceByName("en-us") == EE_OK ? State::Ready : State::NoVoice;
    }
    if (state == State::NoSynthesiser)
        throw Error(ErrorKind::Dependency, "eSpeak NG could not start (install espeak-ng-data) for the transcript's unknown words");
    if (state == State::NoVoice) throw Error(ErrorKind::Dependency, "eSpeak NG has no en-us voice (install espeak-ng-data)");
    for (std::size_t i = 0; i < words.size(); ++i) {
        const void* text = words[i].c_str();
        std::string mnemonics;
        // Phonemes separated by '_' (bits 8-23 of phonememode), ASCII mnemonics (bit 1 clear).
        while (text) {
            const char* p = espeak_TextToPhonemes(&text, espeakCHARS_UTF8, '_' << 8);
            if (p) mnemonics += std::string(p) + "_";
        }
        out[i] = espeak_to_arpabet(mnemonics);
    }
    return out;
}

}  // namespace

std::string read_transcript(const std::filesystem::path& path) {
    std::error_code ec;
    if (!std::filesystem::exists(path, ec))
        throw Error(ErrorKind::Audio, path.string() + ": transcript not found");
    if (std::filesystem::is_directory(path, ec))
        throw Error(ErrorKind::Audio, path.string() + ": the transcript is a directory, not a text file");
    std::ifstream in(path, std::ios::binary);
    std::ostringstream buffer;
    if (!in || !(buffer << in.rdbuf()) ) {
        if (in && in.peek() == std::char_traits<char>::eof()) throw Error(ErrorKind::Audio, path.string() + ": the transcript is empty");
        throw Error(ErrorKind::Audio, path.string() + ": cannot read the transcript");
    }
    std::string text = buffer.str();
    if (text.size() > 16u * 1024 * 1024)
        throw Error(ErrorKind::Audio, path.string() + ": the transcript is larger than 16 MiB; is it the right file?");
    if (text.compare(0, 3, "\xEF\xBB\xBF") == 0) text.erase(0, 3);
    std::size_t line = 1;
    for (std::size_t i = 0; i < text.size();) {
        const std::size_t n = utf8_length(text, i);
        if (n == 0)
            throw Error(ErrorKind::Audio, path.string() + " line " + std::to_string(line) + ": not UTF-8 text (byte " +
                                              std::to_string(i) + "); save the transcript as UTF-8");
        if (text[i] == '\0') throw Error(ErrorKind::Audio, path.string() + ": holds a NUL byte; a transcript is plain text");
        if (text[i] == '\n') ++line;
        i += n;
    }
    if (split_words(text).empty()) throw Error(ErrorKind::Audio, path.string() + ": the transcript is empty (no words)");
    return text;
}

std::vector<std::vector<std::string>> transcript_phones(const std::string& text, const PhoneModels& models) {
    const std::vector<std::string> words = split_words(text);
    const std::set<std::string> wanted(words.begin(), words.end());
    const auto dict = lookup_cmudict(models.dict, wanted);
    std::vector<std::string> unknown;
    for (const std::string& w : wanted)
        if (!dict.count(w)) unknown.push_back(w);
    const std::vector<std::vector<std::string>> spoken = espeak_pronounce(unknown);
    std::vector<std::vector<std::string>> out;
    for (const std::string& w : words) {
        const auto it = dict.find(w);
        std::vector<std::string> phones =
            it != dict.end() ? it->second
                             : spoken[static_cast<std::size_t>(std::lower_bound(unknown.begin(), unknown.end(), w) - unknown.begin())];
        phones.erase(std::remove_if(phones.begin(), phones.end(), [](const std::string& p) { return !is_arpabet_phone(p) || p == "SIL"; }),
                     phones.end());
        if (!phones.empty()) out.push_back(std::move(phones));
    }
    return out;
}

std::vector<TimedPhone> align_transcript(const Audio& audio, const std::vector<std::vector<std::string>>& words,
                                         const PhoneOptions& options) {
    std::vector<TimedPhone> out;
    if (words.empty()) return out;
    const PhoneModels models = find_phone_models();
    // Wide beams: the grammar allows essentially one path, and narrower ones (the recognition's 1e-20,
    // even 1e-60) pruned it away on a third of the dev corpus ("Final result does not match the
    // grammar"); a linear grammar keeps few states alive even so. Where the first search still loses
    // the path, a second one with wider beams, the word exits' too, is tried: the 10 dB SNR copy of a
    // dev utterance loses it at word exits of 1e-100 and keeps it from 1e-160. Only a failed search is
    // repeated, so what aligns at once aligns as before.
    const std::array<std::array<const char*, 2>, 2> passes{{{"1e-120", "1e-100"}, {"1e-300", "1e-300"}}};
    const std::vector<std::int16_t> pcm = phones::to_16k_pcm(audio);
    std::string rule = "#JSGF V1.0;\ngrammar transcript;\npublic <utterance> = [ sil ]";
    std::size_t expected = 0;
    for (const auto& w : words) {
        for (const std::string& p : w) {
            std::string word = p;
            std::transform(word.begin(), word.end(), word.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
            rule += " " + word;
            ++expected;
        }
        rule += " [ sil ]";
    }
    rule += ";\n";
    std::set<std::string> used{"SIL"};
    for (const auto& w : words) used.insert(w.begin(), w.end());
    for (const auto& [beam, word_beam] : passes) {
        // Started in allphone mode with an empty dictionary: without a search of its own pocketsphinx
        // would load the full word language model and CMUdict, seconds of start-up this never uses.
        const phones::Decoder decoder({"-hmm", models.hmm.string(), "-allphone", models.phone_lm.string(), "-dict", "/dev/null",
                                       "-beam", beam, "-pbeam", beam, "-wbeam", word_beam, "-remove_silence", "no", "-samprate",
                                       "16000", "-fsgusefiller", "no", "-bestpath", "no"},
                                      options.verbose);
        ps_decoder_t* ps = decoder.get();
        for (const std::string& p : used) {
            std::string word = p;
            std::transform(word.begin(), word.end(), word.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
            if (ps_add_word(ps, word.c_str(), p.c_str(), FALSE) < 0)
                throw Error(ErrorKind::Internal, "pocketsphinx refused the phone word " + word);
        }
        if (ps_set_jsgf_string(ps, "transcript", rule.c_str()) < 0 || ps_set_search(ps, "transcript") < 0)
            throw Error(ErrorKind::Internal, "pocketsphinx rejected the transcript grammar");
        out = decoder.decode(pcm, 0.0);
        // The best path must be the whole grammar: the search ends on the best partial path when the
        // recording does not fit the transcript (another text, a cut recording).
        std::size_t spoken = 0;
        for (const TimedPhone& p : out) spoken += p.phone != "SIL";
        if (spoken == expected) break;
        if (options.verbose) {
            std::string path;
            for (const TimedPhone& p : out) path += " " + p.phone;
            std::cerr << "promanim: alignment (beam " << beam << ") reached " << spoken << " of the transcript's " << expected
                      << " phones:" << path << "\n";
        }
        out.clear();
    }
    return out;
}

}  // namespace promanim

namespace promanim {

LipSyncSource resolve_lipsync_source(LipSyncSource profile, std::optional<LipSyncSource> cli, bool have_transcript) {
    if (have_transcript) {
        if (cli && *cli != LipSyncSource::Transcript)
            throw Error(ErrorKind::Usage, std::string("--transcript aligns the transcript's phones; it cannot be combined with "
                                                      "--lipsync ") + to_string(*cli));
        return LipSyncSource::Transcript;
    }
    const LipSyncSource source = cli.value_or(profile);
    if (source == LipSyncSource::Transcript)
        throw Error(ErrorKind::Usage, "the lip-sync source is transcript (profile lipsync.source) but no transcript was given: "
                                      "pass --transcript FILE (batch: a transcript column) or choose --lipsync phonetic");
    return source;
}

namespace {

// pocketsphinx's phone models have three emitting states without skips: a phone lasts at least three
// 10 ms frames, so a transcript with more phones than that fills cannot be this recording's.
constexpr double kMinPhoneS = 0.03;
// A detected vowel counts as inside a pause when its peak is this far inside it: the aligned phones
// and the detected vowels come from different analyses, whose edges differ by a frame or two.
constexpr double kPauseMarginS = 0.02;

// Seconds with two decimals, independent of the locale.
std::string seconds_text(double s) {
    char buffer[32];
    const auto r = std::to_chars(buffer, buffer + sizeof buffer, s, std::chars_format::fixed, 2);
    return std::string(buffer, r.ptr) + " s";
}

std::size_t count_vowels(const std::vector<std::vector<std::string>>& words) {
    std::size_t n = 0;
    for (const auto& w : words) n += static_cast<std::size_t>(std::count_if(w.begin(), w.end(), is_vowel_phone));
    return n;
}

}  // namespace

std::string implausible_transcript(const std::vector<std::vector<std::string>>& words, const SpeechAnalysis& analysis,
                                   const LipSyncParams& params) {
    std::size_t phones = 0;
    for (const auto& w : words) phones += w.size();
    if (static_cast<double>(phones) * kMinPhoneS > analysis.duration_s)
        return "its " + std::to_string(phones) + " phones cannot fit in " + seconds_text(analysis.duration_s);
    // Vowels are the one unit both sides count without aligning anything: the transcript's from the
    // dictionary, the recording's from the analysis (vowel F1 0.96 on the dev corpus, where the two
    // counts differ by 0.77-1.25 times). The + 2 keeps a short phrase's one missed vowel from counting
    // as a factor of two.
    const double text = static_cast<double>(count_vowels(words)) + 2.0;
    const double heard = static_cast<double>(analysis.vowels.size()) + 2.0;
    if (text > params.transcript_vowel_ratio * heard || heard > params.transcript_vowel_ratio * text)
        return "it has " + std::to_string(count_vowels(words)) + " vowels, the recording " + std::to_string(analysis.vowels.size());
    return {};
}

std::string misaligned_transcript(const std::vector<TimedPhone>& aligned, const SpeechAnalysis& analysis,
                                  const LipSyncParams& params) {
    if (analysis.vowels.empty()) return {};
    // The search always ends somewhere: a transcript of half the recording "aligns" with the other half
    // in its last pause. Detected vowels inside the aligned pauses are speech the text does not cover.
    std::size_t in_pauses = 0;
    std::size_t k = 0;
    for (const Vowel& v : analysis.vowels) {
        while (k < aligned.size() && aligned[k].end_s - kPauseMarginS <= v.peak_s) ++k;
        if (k < aligned.size() && aligned[k].phone == "SIL" && aligned[k].end_s - aligned[k].start_s >= kPhonePauseS &&
            aligned[k].start_s + kPauseMarginS <= v.peak_s)
            ++in_pauses;
    }
    const double share = static_cast<double>(in_pauses) / static_cast<double>(analysis.vowels.size());
    if (share > params.transcript_vowels_in_pauses)
        return std::to_string(in_pauses) + " of the " + std::to_string(analysis.vowels.size()) +
               " vowels heard fall in its pauses";
    return {};
}

std::vector<TimedPhone> timed_phones(const Audio& audio, const SpeechAnalysis& analysis, const LipSyncParams& lipsync,
                                     const std::string& transcript, const PhoneOptions& options,
                                     std::vector<std::string>& warnings) {
    if (lipsync.source == LipSyncSource::Transcript) {
        const auto words = transcript_phones(transcript, find_phone_models());
        // Checked before decoding, so another text falls back at once instead of after a search.
        std::string why = implausible_transcript(words, analysis, lipsync);
        if (why.empty()) {
            std::vector<TimedPhone> aligned = align_transcript(audio, words, options);
            why = aligned.empty() ? "the search did not reach its end" : misaligned_transcript(aligned, analysis, lipsync);
            if (why.empty()) return aligned;
        }
        warnings.push_back("the transcript could not be aligned to the recording (" + why +
                           "; is it the text that was spoken?): the lip sync uses recognised phones instead (--lipsync phonetic)");
        return recognise_phones(audio, analysis, options);
    }
    if (lipsync.source == LipSyncSource::Phonetic) return recognise_phones(audio, analysis, options);
    return {};
}

}  // namespace promanim
