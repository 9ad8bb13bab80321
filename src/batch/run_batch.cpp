// The batch runner: a fixed pool of threads, each taking the next job and running it to completion
// before taking another, so at most `workers` jobs hold memory at once. Every job is one
// run_pipeline call (deterministic), so the bytes of an output do not depend on the pool size.
#include <atomic>
#include <chrono>
#include <map>
#include <mutex>
#include <thread>

#include <nlohmann/json.hpp>

#include "promanim/batch.hpp"
#include "promanim/error.hpp"
#include "promanim/gltf_writer.hpp"
#include "profile/json_reader.hpp"

namespace promanim {

namespace {

using json = nlohmann::json;

double seconds_since(std::chrono::steady_clock::time_point start) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

json overrides_json(const RunRequest& r) {
    json o = json::object();
    o["seed"] = r.seed ? json(*r.seed) : json(nullptr);
    o["fps"] = r.fps ? json(*r.fps) : json(nullptr);
    o["max_audio_s"] = r.max_audio_s ? json(*r.max_audio_s) : json(nullptr);
    // What the file holds changes with these, so an output written without them is not up to date.
    const OutputChoices& c = r.choices;
    o["animation_index"] = c.place ? json(*c.place == AnimationPlace::First ? "first" : "last") : json(nullptr);
    o["source_clips"] = c.keep_source_clips ? json(*c.keep_source_clips) : json(nullptr);
    o["textures"] = c.keep_textures;
    // A review page asked for with and without its media are different pages.
    if (r.report_out) o["report_media"] = r.report_media;
    // The lip sync follows the transcript's words: another text is another animation.
    o["lipsync"] = r.lipsync ? json(to_string(*r.lipsync)) : json(nullptr);
    o["transcript_sha256"] = nullptr;
    if (r.transcript) try {
            o["transcript_sha256"] = sha256_file(*r.transcript);
        } catch (const Error&) {
            o["transcript_sha256"] = "missing";  // the run reports it
        }
    return o;
}

// Inputs shared by many jobs (the rig, the profile) are hashed once per batch.
class HashCache {
public:
    std::string get(const std::filesystem::path& path) {
        const std::filesystem::path key = path.lexically_normal();
        {
            std::lock_guard lock(mutex_);
            if (const auto it = hashes_.find(key); it != hashes_.end()) return it->second;
        }
        std::string hash = sha256_file(path);
        std::lock_guard lock(mutex_);
        hashes_.emplace(key, hash);
        return hash;
    }

private:
    std::mutex mutex_;
    std::map<std::filesystem::path, std::string> hashes_;
};

std::optional<InputHashes> hash_inputs(const RunRequest& r, HashCache& cache) {
    try {
        InputHashes h;
        h.audio = sha256_file(r.audio);
        h.rig = cache.get(r.rig);
        h.profile = cache.get(r.profile);
        return h;
    } catch (const Error&) {
        return std::nullopt;  // a missing input: run_pipeline reports it with the right kind
    }
}

}  // namespace

std::string describe_exception(const std::exception& e) {
    std::string out = e.what();
    try {
        std::rethrow_if_nested(e);
    } catch (const std::exception& inner) {
        out += "; because: " + describe_exception(inner);
    } catch (...) {
    }
    for (char& c : out)
        if (c == '\n') c = ' ';
    return out;
}

std::filesystem::path sidecar_path(const std::filesystem::path& output) {
    return output.parent_path() / (output.filename().string() + ".promanim.json");
}

std::string sidecar_json(const BatchJob& job, const InputHashes& hashes, const std::string& output_sha256,
                         const RunReport& report, double total_seconds) {
    const RunRequest& r = job.request;
    auto input = [](const std::filesystem::path& p, const std::string& hash) {
        std::error_code ec;
        const auto size = std::filesystem::file_size(p, ec);
        return json{{"path", p.string()}, {"sha256", hash}, {"bytes", ec ? 0 : size}};
    };
    json timings = json::object();
    for (const auto& [stage, s] : report.stage_seconds) timings[stage] = s;
    json doc{
        {"format", "promanim-sidecar"},
        {"format_version", 1},
        {"promanim_version", PROMANIM_VERSION},
        {"job", {{"index", job.index}, {"source", job.source}}},
        {"inputs", {{"audio", input(r.audio, hashes.audio)}, {"rig", input(r.rig, hashes.rig)},
                    {"profile", input(r.profile, hashes.profile)}}},
        {"profile_sha256", hashes.profile},
        {"overrides", overrides_json(r)},
        {"seed", report.seed},
        {"fps", report.fps},
        {"output", {{"path", r.output.string()}, {"sha256", output_sha256}, {"bytes", report.bytes_written}}},
        {"report", r.report_out ? json(r.report_out->string()) : json(nullptr)},
        {"counts",
         {{"audio_s", report.audio_s},
          {"vowels", report.vowels},
          {"clips", report.clips},
          {"blinks", report.blinks},
          {"channels", report.channels},
          {"keys_before_reduction", report.keys_before},
          {"keys", report.keys_after}}},
        {"warnings", report.warnings},
        {"timings_s", {{"stages", timings}, {"total", total_seconds}}},
    };
    return doc.dump(2) + "\n";
}

bool is_up_to_date(const BatchJob& job, const InputHashes& hashes) {
    const RunRequest& r = job.request;
    std::error_code ec;
    const auto out_time = std::filesystem::last_write_time(r.output, ec);
    if (ec) return false;
    std::vector<const std::filesystem::path*> inputs{&r.audio, &r.rig, &r.profile};
    if (r.transcript) inputs.push_back(&*r.transcript);
    for (const auto* input : inputs) {
        const auto t = std::filesystem::last_write_time(*input, ec);
        if (ec || !(out_time > t)) return false;
    }
    if (r.report_out && !std::filesystem::exists(*r.report_out, ec)) return false;
    try {
        json doc = json::parse(read_text_file(sidecar_path(r.output), ErrorKind::Output, "side-car manifest"));
        return doc.at("promanim_version") == PROMANIM_VERSION && doc.at("inputs").at("audio").at("sha256") == hashes.audio &&
               doc.at("inputs").at("rig").at("sha256") == hashes.rig &&
               doc.at("inputs").at("profile").at("sha256") == hashes.profile && doc.at("overrides") == overrides_json(r) &&
               doc.at("output").at("sha256") == sha256_file(r.output);
    } catch (const std::exception&) {
        return false;  // no side-car, not JSON, or not ours: redo the job
    }
}

std::vector<JobResult> run_batch(const std::vector<BatchJob>& jobs, const BatchOptions& options,
                                 const std::function<void(const BatchEvent&)>& observer) {
    std::vector<JobResult> results(jobs.size());
    std::atomic<std::size_t> next{0};
    std::atomic<bool> stop{false};
    std::mutex observer_mutex;
    HashCache cache;
    auto notify = [&](const BatchEvent& e) {
        std::lock_guard lock(observer_mutex);
        if (observer) observer(e);
    };

    auto run_one = [&](std::size_t position) {
        const BatchJob& job = jobs[position];
        const RunRequest& r = job.request;
        JobResult& result = results[position];
        const auto start = std::chrono::steady_clock::now();
        notify({BatchEvent::Type::JobStart, position, {}, nullptr});
        try {
            std::error_code ec;
            if (options.skip_existing && std::filesystem::exists(r.output, ec)) {
                result.status = JobStatus::Exists;
            } else {
                std::optional<InputHashes> hashes;
                const bool candidate = options.check_up_to_date && std::filesystem::exists(r.output, ec) &&
                                       std::filesystem::exists(sidecar_path(r.output), ec);
                if (candidate || options.write_sidecar) hashes = hash_inputs(r, cache);
                if (candidate && hashes && is_up_to_date(job, *hashes)) {
                    result.status = JobStatus::UpToDate;
                } else {
                    for (const auto& out : {std::optional(r.output), r.report_out})
                        if (out && !out->parent_path().empty()) std::filesystem::create_directories(out->parent_path(), ec);
                    // Jobs already run on every core: each job keeps to one thread.
                    RunRequest request = r;
                    if (options.workers > 1 && request.threads == 0) request.threads = 1;
                    result.report = run_pipeline(request);
                    if (options.write_sidecar) {
                        if (!hashes) hashes = hash_inputs(r, cache);
                        if (!hashes) throw Error(ErrorKind::Output, "an input changed or vanished while the job ran");
                        write_file_atomically(sidecar_path(r.output),
                                              sidecar_json(job, *hashes, sha256_file(r.output), result.report,
                                                           seconds_since(start)));
                    }
                    result.status = JobStatus::Succeeded;
                }
            }
        } catch (const Error& e) {
            result.status = JobStatus::Failed;
            result.kind = e.kind();
            result.reason = describe_exception(e);
        } catch (const std::bad_alloc&) {
            result.status = JobStatus::Failed;
            result.kind = ErrorKind::Internal;
            result.reason = "out of memory";
        } catch (const std::exception& e) {
            result.status = JobStatus::Failed;
            result.kind = ErrorKind::Internal;
            result.reason = describe_exception(e);
        }
        result.seconds = seconds_since(start);
        if (result.status == JobStatus::Failed && options.fail_fast) stop = true;
        for (const std::string& w : result.report.warnings) notify({BatchEvent::Type::Warning, position, w, nullptr});
        notify({BatchEvent::Type::JobDone, position, {}, &result});
    };

    auto worker = [&] {
        while (!stop) {
            const std::size_t position = next.fetch_add(1);
            if (position >= jobs.size()) return;
            run_one(position);
        }
    };
    const unsigned count = std::max(1u, std::min<unsigned>(options.workers, static_cast<unsigned>(jobs.size())));
    if (count == 1) {
        worker();  // no thread for the common CI case of --jobs 1
    } else {
        std::vector<std::thread> pool;
        pool.reserve(count);
        for (unsigned i = 0; i < count; ++i) pool.emplace_back(worker);
        for (std::thread& t : pool) t.join();
    }
    return results;
}

}  // namespace promanim
