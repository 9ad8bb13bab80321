// Phones stage (issue 13, item 2): timed phones for the `phonetic` and `transcript` lip-sync sources,
// from Debian's pocketsphinx 0.8+5prealpha (phone recognition in allphone mode, or forced alignment of
// a transcript through a JSGF grammar of its phones). The lip sync turns them into the same mouth
// events and jaw curve the acoustic source gives (src/schedule/lipsync_phones.cpp).
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "promanim/analysis.hpp"
#include "promanim/audio.hpp"
#include "promanim/profile.hpp"

namespace promanim {

// Where the stage finds pocketsphinx's US English models (the pocketsphinx-en-us package).
struct PhoneModels {
    std::filesystem::path hmm;       // acoustic model folder (mdef, means, ...)
    std::filesystem::path phone_lm;  // phone language model for allphone mode
    std::filesystem::path dict;      // CMUdict pronunciations
};

// The models under $PROMANIM_POCKETSPHINX_MODEL (a folder laid out like Debian's), else
// /usr/share/pocketsphinx/model/en-us. Throws Error(Dependency) naming what is missing and the package.
PhoneModels find_phone_models();

struct PhoneOptions {
    unsigned threads = 0;    // decoders running at once; 0 = every core
    bool verbose = false;    // pocketsphinx's own log to stderr (silenced otherwise)
};

// The spans the recording is decoded in, split in the middle of the pauses between the analysis's tone
// units (a fresh pocketsphinx stream per span, or the timings drift); they cover [0, duration) without gaps.
std::vector<std::pair<double, double>> utterance_spans(const SpeechAnalysis& analysis, double min_pause_s);

// Phone recognition (allphone mode, context-independent phones, the en-us phone LM), each span on its
// own stream, spans decoded on `threads` decoders; the result is in time order whatever the threads.
std::vector<TimedPhone> recognise_phones(const Audio& audio, const SpeechAnalysis& analysis, const PhoneOptions& options);

// A transcript's text: read as UTF-8 (a BOM is skipped). Throws Error(Audio) naming the file when it
// is missing, unreadable, not UTF-8 or holds no word.
std::string read_transcript(const std::filesystem::path& path);

// The transcript's words as ARPAbet phones: CMUdict first, eSpeak NG's letter-to-sound (US English)
// for the words it lacks. One inner list per word.
std::vector<std::vector<std::string>> transcript_phones(const std::string& text, const PhoneModels& models);

// Forced alignment of the transcript's phones to the whole recording (a JSGF grammar whose words are
// its phones in order, an optional silence between words). Returns an empty list when the decoder
// cannot reach the grammar's end (the caller falls back to recognition with a warning).
std::vector<TimedPhone> align_transcript(const Audio& audio, const std::vector<std::vector<std::string>>& words,
                                         const PhoneOptions& options);

// Phone classes the lip sync needs, by ARPAbet name (upper case).
bool is_vowel_phone(const std::string& phone);
bool is_bilabial_phone(const std::string& phone);  // P B M: the lips shut
bool is_arpabet_phone(const std::string& phone);  // one of CMUdict's 39, or SIL
// eSpeak NG's ASCII phoneme mnemonics (en-us, as espeak_TextToPhonemes writes them, separated) to
// ARPAbet; unknown ones are dropped.
std::vector<std::string> espeak_to_arpabet(const std::string& espeak_phonemes);

}  // namespace promanim

namespace promanim {

// The source a run uses: a transcript selects `transcript`; else --lipsync (`cli`); else the profile's.
// Throws Error(Usage) when they conflict (--transcript with --lipsync acoustic or phonetic) or when the
// source is `transcript` and no transcript was given.
LipSyncSource resolve_lipsync_source(LipSyncSource profile, std::optional<LipSyncSource> cli, bool have_transcript);

// Why a transcript's phones (transcript_phones) cannot be this recording's text, checked before any
// decoding: more phones than the recording can hold, or a vowel count that differs from the detected
// vowels' by more than params.transcript_vowel_ratio. Empty when it is plausible.
std::string implausible_transcript(const std::vector<std::vector<std::string>>& words, const SpeechAnalysis& analysis,
                                   const LipSyncParams& params);

// Why an alignment (align_transcript) left the recording's speech without text: more than
// params.transcript_vowels_in_pauses of the detected vowels inside its pauses. Empty when it covers them.
std::string misaligned_transcript(const std::vector<TimedPhone>& aligned, const SpeechAnalysis& analysis,
                                  const LipSyncParams& params);

// The phones of a run for its source (lipsync.source): recognised (phonetic), or aligned to `transcript`
// and recognised instead, with a warning saying why, when the transcript is implausible, the alignment
// fails or leaves speech uncovered. Empty for the acoustic and amplitude sources.
std::vector<TimedPhone> timed_phones(const Audio& audio, const SpeechAnalysis& analysis, const LipSyncParams& lipsync,
                                     const std::string& transcript, const PhoneOptions& options,
                                     std::vector<std::string>& warnings);

}  // namespace promanim
