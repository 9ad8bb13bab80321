// Batch production (docs/batch.md): many run_pipeline jobs from a manifest or a list of audio files,
// sliced into shards for clusters, run on a pool of threads, each output with a side-car manifest
// of what made it. Every job is one run_pipeline call, so output bytes do not depend on --jobs.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <nettle/sha2.h>

#include "promanim/error.hpp"
#include "promanim/pipeline.hpp"

namespace promanim {

// ---- SHA-256 (FIPS 180-4), for the side-car manifest ------------------------------------------

// nettle's sha256 (nettle-dev), which uses the CPU's SHA instructions where there are any: 6x the
// former hand-written one on the CI machine (bench/sha256_bench.cpp, docs/batch.md).
class Sha256 {
public:
    Sha256();
    void update(const void* data, std::size_t size);
    std::string hex_digest();  // lower-case hex; call once

private:
    sha256_ctx ctx_;
};

std::string sha256_hex(const std::string& bytes);
// Throws Error(Output) naming the file when it cannot be read.
std::string sha256_file(const std::filesystem::path& path);

// ---- Jobs and manifests ---------------------------------------------------------------------------

struct BatchJob {
    std::size_t index = 0;  // 0-based position in the whole manifest (before sharding)
    std::string source;     // where it came from, for messages: "jobs.csv row 4", "argument 2"
    RunRequest request;
};

// Values a manifest row may leave out; the command line's --rig, --profile, --seed, --fps.
struct JobDefaults {
    std::optional<std::filesystem::path> rig;
    std::optional<std::filesystem::path> profile;
    std::optional<std::uint64_t> seed;
    std::optional<double> fps;
    std::optional<std::filesystem::path> report_dir;  // report per job: DIR/STEM.report.html
    bool report_beside_output = false;                // report per job: OUT_STEM.report.html
    OutputChoices choices;                            // --animation-index, --no-source-clips, --no-textures
};

// Parses a CSV (RFC 4180: header row, quoted fields with "" escapes, CRLF or LF) or JSON Lines
// manifest (one object per line; blank lines and lines starting with # are skipped). Keys: audio,
// output (required), rig, profile (required unless given in defaults), seed, fps, max_audio_s,
// report (optional). Relative paths are resolved against `base_dir` (the manifest's folder).
// Throws Error(Usage) naming the manifest, the row and the problem.
enum class ManifestFormat { Csv, Jsonl };
std::vector<BatchJob> parse_manifest(const std::string& text, ManifestFormat format, const std::string& manifest_name,
                                     const std::filesystem::path& base_dir, const JobDefaults& defaults);
// Reads the file and picks the format from its extension (.csv, .jsonl or .ndjson).
std::vector<BatchJob> read_manifest(const std::filesystem::path& manifest, const JobDefaults& defaults);
bool is_manifest_path(const std::filesystem::path& path);

// The shorthand: one job per audio file, output DIR/STEM.glb. Defaults must carry rig and profile.
std::vector<BatchJob> jobs_from_audio_files(const std::vector<std::filesystem::path>& audio,
                                            const std::filesystem::path& output_dir, const JobDefaults& defaults);

// Two jobs writing the same file (or a job writing another's input) is a usage error naming both.
void check_distinct_outputs(const std::vector<BatchJob>& jobs);

// ---- Shards -----------------------------------------------------------------------------------------

// Shard I of N (1-based). Job k (0-based manifest order) belongs to shard (k mod N) + 1: stable for a
// given manifest, disjoint, and together the N shards hold every job exactly once.
struct Shard {
    std::size_t index = 1;
    std::size_t count = 1;
};
// "I/N" with 1 <= I <= N; throws Error(Usage).
Shard parse_shard(const std::string& text);
bool in_shard(std::size_t job_index, const Shard& shard);
std::vector<BatchJob> select_shard(const std::vector<BatchJob>& jobs, const Shard& shard);

// ---- Side-car manifest ------------------------------------------------------------------------------

// OUT.promanim.json beside OUT (docs/batch.md "Side-car manifest").
std::filesystem::path sidecar_path(const std::filesystem::path& output);

struct InputHashes {
    std::string audio, rig, profile;  // SHA-256 hex
};

std::string sidecar_json(const BatchJob& job, const InputHashes& hashes, const std::string& output_sha256,
                         const RunReport& report, double total_seconds);

// True when OUT exists, is newer than every input, and OUT.promanim.json records the same promanim
// version, the same input hashes, the same overrides and the output's current hash.
bool is_up_to_date(const BatchJob& job, const InputHashes& hashes);

// ---- Running --------------------------------------------------------------------------------------

struct BatchOptions {
    unsigned workers = 1;        // jobs at once; each holds one job's memory at a time
    bool fail_fast = false;      // after a failure, start no new job
    bool skip_existing = false;  // a job whose output exists is skipped, unchecked
    bool check_up_to_date = true;  // a job whose output is up to date (is_up_to_date) is skipped
    bool write_sidecar = true;
};

enum class JobStatus { NotRun, Succeeded, UpToDate, Exists, Failed };

struct JobResult {
    JobStatus status = JobStatus::NotRun;
    ErrorKind kind = ErrorKind::Internal;  // when Failed
    std::string reason;                    // when Failed: the error chain on one line
    RunReport report;                      // when Succeeded
    double seconds = 0.0;
};

// What the runner tells its observer, in the order things happen (calls are serialised).
struct BatchEvent {
    enum class Type { JobStart, Warning, JobDone };
    Type type = Type::JobStart;
    std::size_t position = 0;  // into the job list given to run_batch
    std::string message;       // Warning
    const JobResult* result = nullptr;  // JobDone
};

// Runs every job on `options.workers` threads; never throws for a job's failure (it is recorded in
// the result). Results are in the order of `jobs`.
std::vector<JobResult> run_batch(const std::vector<BatchJob>& jobs, const BatchOptions& options,
                                 const std::function<void(const BatchEvent&)>& observer);

// The chain of an exception (std::throw_with_nested) on one line: "outer: because: inner".
std::string describe_exception(const std::exception& e);

}  // namespace promanim
