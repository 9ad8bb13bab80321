// SHA-256 (FIPS 180-4) by nettle: the side-car manifest names each input by its hash so a CI job can
// tell which input changed. Checked against the NIST example vectors in test_batch.cpp.
// nettle replaced a hand-written implementation: 6x its throughput on the same buffer in the same run
// (bench/sha256_bench.cpp keeps the old one as the baseline), since nettle picks the CPU's SHA
// extensions at run time; the digest is the same bits either way.
#include <array>
#include <cstdint>
#include <fstream>

#include "promanim/batch.hpp"
#include "promanim/error.hpp"

namespace promanim {

Sha256::Sha256() { sha256_init(&ctx_); }

void Sha256::update(const void* data, std::size_t size) { sha256_update(&ctx_, size, static_cast<const std::uint8_t*>(data)); }

std::string Sha256::hex_digest() {
    std::array<std::uint8_t, SHA256_DIGEST_SIZE> digest;
    sha256_digest(&ctx_, digest.size(), digest.data());
    static constexpr char kHex[] = "0123456789abcdef";
    std::string out;
    out.reserve(2 * digest.size());
    for (std::uint8_t b : digest) {
        out.push_back(kHex[b >> 4]);
        out.push_back(kHex[b & 0xf]);
    }
    return out;
}

std::string sha256_hex(const std::string& bytes) {
    Sha256 h;
    h.update(bytes.data(), bytes.size());
    return h.hex_digest();
}

std::string sha256_file(const std::filesystem::path& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw Error(ErrorKind::Output, path.string() + ": cannot be read to compute its SHA-256");
    Sha256 h;
    std::array<char, 1 << 16> chunk;
    while (in) {
        in.read(chunk.data(), chunk.size());
        h.update(chunk.data(), static_cast<std::size_t>(in.gcount()));
    }
    if (in.bad()) throw Error(ErrorKind::Output, path.string() + ": read error while computing its SHA-256");
    return h.hex_digest();
}

}  // namespace promanim
