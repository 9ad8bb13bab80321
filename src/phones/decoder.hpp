// pocketsphinx's decoder behind RAII (src/phones/): one owner each for the configuration and the
// decoder, so no error path leaks either, and the one way this project runs an utterance through it.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "promanim/phones.hpp"

struct cmd_ln_s;
struct ps_decoder_s;

namespace promanim::phones {

struct ConfigFree {
    void operator()(cmd_ln_s* config) const;
};
struct DecoderFree {
    void operator()(ps_decoder_s* decoder) const;
};

// A decoder with its configuration. The configuration is kept because the decoder holds a pointer
// into it (ps_init retains it; each release drops one reference).
class Decoder {
public:
    // `args` are pocketsphinx's command-line options (name, value, name, value...). Throws
    // Error(Dependency) when the models cannot be loaded.
    Decoder(const std::vector<std::string>& args, bool verbose);
    ps_decoder_s* get() const { return decoder_.get(); }

    // One fresh stream over `samples` (16 kHz): ps_start_utt, the samples, ps_end_utt. Returns the
    // best path's segments with times offset by offset_s; noise fillers and silences become "SIL".
    std::vector<TimedPhone> decode(const std::vector<std::int16_t>& samples, double offset_s) const;

private:
    std::unique_ptr<cmd_ln_s, ConfigFree> config_;
    std::unique_ptr<ps_decoder_s, DecoderFree> decoder_;
};

// The audio as 16 kHz 16-bit samples, what the en-us models were trained on.
std::vector<std::int16_t> to_16k_pcm(const Audio& audio);

// pocketsphinx's log is process-wide: sets it to stderr when verbose, off otherwise. Call before
// creating decoders; thread-safe.
void set_pocketsphinx_log(bool verbose);

}  // namespace promanim::phones
