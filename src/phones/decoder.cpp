#include "phones/decoder.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <mutex>

#include <pocketsphinx.h>
#include <sphinxbase/err.h>

#include "promanim/error.hpp"

namespace promanim::phones {

void ConfigFree::operator()(cmd_ln_s* config) const { cmd_ln_free_r(config); }
void DecoderFree::operator()(ps_decoder_s* decoder) const { ps_free(decoder); }

void set_pocketsphinx_log(bool verbose) {
    static std::mutex mutex;
    const std::lock_guard<std::mutex> lock(mutex);
    // The library writes its progress (hundreds of lines per decoder) to stderr by default.
    err_set_logfp(verbose ? stderr : nullptr);
}

Decoder::Decoder(const std::vector<std::string>& args, bool verbose) {
    // cmd_ln_init takes a NULL-terminated list of C strings and copies them; unused slots stay NULL.
    constexpr std::size_t kSlots = 40;
    if (args.size() + 1 > kSlots || args.size() % 2)
        throw Error(ErrorKind::Internal, "pocketsphinx options: " + std::to_string(args.size()) + " strings");
    std::array<const char*, kSlots> a{};
    for (std::size_t i = 0; i < args.size(); ++i) a[i] = args[i].c_str();
    set_pocketsphinx_log(verbose);
    config_.reset(cmd_ln_init(nullptr, ps_args(), TRUE, a[0], a[1], a[2], a[3], a[4], a[5], a[6], a[7], a[8], a[9], a[10],
                              a[11], a[12], a[13], a[14], a[15], a[16], a[17], a[18], a[19], a[20], a[21], a[22], a[23],
                              a[24], a[25], a[26], a[27], a[28], a[29], a[30], a[31], a[32], a[33], a[34], a[35], a[36],
                              a[37], a[38], a[39], static_cast<const char*>(nullptr)));
    if (!config_) throw Error(ErrorKind::Internal, "pocketsphinx rejected its options (run with --verbose to see why)");
    decoder_.reset(ps_init(config_.get()));
    if (!decoder_)
        throw Error(ErrorKind::Dependency,
                    "pocketsphinx could not load its US English models (install pocketsphinx-en-us; --verbose shows why)");
}

std::vector<TimedPhone> Decoder::decode(const std::vector<std::int16_t>& samples, double offset_s) const {
    ps_decoder_t* ps = decoder_.get();
    std::vector<TimedPhone> out;
    if (samples.empty()) return out;
    if (ps_start_utt(ps) < 0) throw Error(ErrorKind::Internal, "pocketsphinx could not start an utterance");
    // In blocks, as pocketsphinx_continuous feeds it: the whole utterance in one call (full_utt)
    // takes another feature path whose phones are much worse (on a corpus sentence, "quick brown fox"
    // became "AW Y G AA").
    constexpr std::size_t kBlock = 2048;
    for (std::size_t at = 0; at < samples.size(); at += kBlock)
        if (ps_process_raw(ps, samples.data() + at, std::min(kBlock, samples.size() - at), FALSE, FALSE) < 0) {
            ps_end_utt(ps);
            throw Error(ErrorKind::Internal, "pocketsphinx could not process an utterance");
        }
    ps_end_utt(ps);
    if (!ps_get_hyp(ps, nullptr)) return out;
    const int frame_rate = cmd_ln_int32_r(config_.get(), "-frate");
    for (ps_seg_t* seg = ps_seg_iter(ps); seg; seg = ps_seg_next(seg)) {
        int first = 0, last = 0;
        ps_seg_frames(seg, &first, &last);
        // The finite-state search also lists each skipped optional word as "(NULL)".
        const char* name = ps_seg_word(seg);
        if (!name || std::string(name) == "(NULL)" || first < 0 || last < first) continue;
        std::string word = name;
        // Fillers (<sil>, [NOISE], +SPN+...) and the silence phone are silence to the mouth.
        if (word.empty() || word[0] == '<' || word[0] == '[' || word[0] == '+' || word == "SIL" || word == "sil")
            word = "SIL";
        else
            std::transform(word.begin(), word.end(), word.begin(), [](unsigned char c) { return static_cast<char>(std::toupper(c)); });
        TimedPhone p{word, offset_s + static_cast<double>(first) / frame_rate, offset_s + static_cast<double>(last + 1) / frame_rate};
        if (!out.empty() && out.back().phone == "SIL" && p.phone == "SIL") out.back().end_s = p.end_s;
        else out.push_back(std::move(p));
    }
    return out;
}

std::vector<std::int16_t> to_16k_pcm(const Audio& audio) {
    const std::vector<float> x = audio.sample_rate_hz == 16000 ? audio.samples : resample(audio.samples, audio.sample_rate_hz, 16000);
    std::vector<std::int16_t> pcm(x.size());
    for (std::size_t i = 0; i < x.size(); ++i)
        pcm[i] = static_cast<std::int16_t>(std::lround(std::clamp(x[i], -1.0f, 1.0f) * 32767.0f));
    return pcm;
}

}  // namespace promanim::phones
