// Phone recognition for the `phonetic` lip-sync source: pocketsphinx in allphone mode with
// context-independent phones and the en-us phone language model, the settings its documentation gives
// for phone timing (-beam/-pbeam 1e-20, -lw 2.0). Two things keep the timings right: silence is not
// removed from the feature stream (-remove_silence no: the voice activity detector would drop frames
// and every later time would be early), and each span between pauses is its own utterance (one
// stream over a long file drifts). The spans are independent, so they are decoded on every core, a
// fresh decoder per span, and stored by span index: the result does not depend on the thread count.
#include <algorithm>
#include <atomic>
#include <cstdlib>
#include <exception>
#include <mutex>
#include <thread>

#include "common/parallel.hpp"
#include "phones/decoder.hpp"
#include "promanim/error.hpp"
#include "promanim/phones.hpp"

namespace promanim {

PhoneModels find_phone_models() {
    std::filesystem::path root = "/usr/share/pocketsphinx/model/en-us";
    const char* env = std::getenv("PROMANIM_POCKETSPHINX_MODEL");
    if (env && *env) root = env;
    PhoneModels m{root / "en-us", root / "en-us-phone.lm.bin", root / "cmudict-en-us.dict"};
    std::error_code ec;
    std::string missing;
    if (!std::filesystem::is_regular_file(m.hmm / "mdef", ec)) missing += "\n  " + (m.hmm / "mdef").string() + " (acoustic model)";
    if (!std::filesystem::is_regular_file(m.phone_lm, ec)) missing += "\n  " + m.phone_lm.string() + " (phone language model)";
    if (!std::filesystem::is_regular_file(m.dict, ec)) missing += "\n  " + m.dict.string() + " (pronunciation dictionary)";
    if (!missing.empty())
        throw Error(ErrorKind::Dependency, "the phonetic and transcript lip sync need pocketsphinx's US English models, "
                                           "which are missing:" + missing +
                                               "\ninstall Debian's pocketsphinx-en-us (or set PROMANIM_POCKETSPHINX_MODEL to "
                                               "a folder laid out like /usr/share/pocketsphinx/model/en-us)");
    return m;
}

std::vector<std::pair<double, double>> utterance_spans(const SpeechAnalysis& analysis, double min_pause_s) {
    std::vector<std::pair<double, double>> spans;
    const double end = analysis.duration_s;
    if (end <= 0.0) return spans;
    double start = 0.0;
    const std::vector<ToneUnit>& units = analysis.tone_units;
    for (std::size_t i = 1; i < units.size(); ++i) {
        const double gap_start = units[i - 1].end_s, gap_end = units[i].start_s;
        if (gap_end - gap_start < min_pause_s) continue;
        // The cut in the middle of the pause leaves each side half of it: the silence pocketsphinx
        // needs around speech, and the consonants before and after the tone unit's vowels.
        const double cut = 0.5 * (gap_start + gap_end);
        if (cut > start) {
            spans.emplace_back(start, cut);
            start = cut;
        }
    }
    spans.emplace_back(start, end);
    return spans;
}

namespace {

// Pause between tone units at which a new utterance starts: shorter pauses keep one stream, so the
// decoder never starts inside a word.
constexpr double kMinPauseS = 0.5;

std::vector<std::string> allphone_args(const PhoneModels& m) {
    return {"-hmm", m.hmm.string(), "-allphone", m.phone_lm.string(), "-allphone_ci", "yes", "-beam", "1e-20",
            "-pbeam", "1e-20", "-lw", "2.0", "-remove_silence", "no", "-samprate", "16000"};
}

}  // namespace

std::vector<TimedPhone> recognise_phones(const Audio& audio, const SpeechAnalysis& analysis, const PhoneOptions& options) {
    const PhoneModels models = find_phone_models();
    const std::vector<std::int16_t> pcm = phones::to_16k_pcm(audio);
    const std::vector<std::pair<double, double>> spans = utterance_spans(analysis, kMinPauseS);
    unsigned threads = resolve_threads(options.threads);
    threads = static_cast<unsigned>(std::min<std::size_t>(threads, spans.size()));
    const std::vector<std::string> args = allphone_args(models);

    std::vector<std::vector<TimedPhone>> per_span(spans.size());
    std::atomic<std::size_t> next{0};
    std::exception_ptr failure;
    std::mutex failure_mutex;
    auto work = [&] {
        try {
            for (std::size_t i; (i = next.fetch_add(1)) < spans.size();) {
                // A decoder per span: pocketsphinx's live cepstral mean carries over from one utterance
                // to the next, so a reused decoder's phones would depend on which spans it decoded
                // before (1 thread gave 214 phones on the example, 4 threads 333).
                const phones::Decoder decoder(args, options.verbose);
                const auto first = static_cast<std::size_t>(std::llround(spans[i].first * 16000.0));
                const auto last = std::min(pcm.size(), static_cast<std::size_t>(std::llround(spans[i].second * 16000.0)));
                if (first >= last) continue;
                const std::vector<std::int16_t> chunk(pcm.begin() + static_cast<std::ptrdiff_t>(first),
                                                      pcm.begin() + static_cast<std::ptrdiff_t>(last));
                per_span[i] = decoder.decode(chunk, static_cast<double>(first) / 16000.0);
            }
        } catch (...) {
            const std::lock_guard<std::mutex> lock(failure_mutex);
            if (!failure) failure = std::current_exception();
            next = spans.size();  // the others stop at their next span
        }
    };
    std::vector<std::thread> pool;
    for (unsigned t = 1; t < threads; ++t) pool.emplace_back(work);
    work();
    for (std::thread& t : pool) t.join();
    if (failure) std::rethrow_exception(failure);

    std::vector<TimedPhone> out;
    for (std::vector<TimedPhone>& span : per_span)
        for (TimedPhone& p : span) {
            p.end_s = std::min(p.end_s, analysis.duration_s);
            if (p.end_s <= p.start_s) continue;
            if (!out.empty() && out.back().phone == "SIL" && p.phone == "SIL") out.back().end_s = p.end_s;
            else out.push_back(std::move(p));
        }
    return out;
}

}  // namespace promanim
