// promanim batch: many jobs from a manifest (CSV or JSON Lines) or a list of audio files, on a pool
// of threads, with a progress bar, JSON events for pipeline tools and a summary. docs/batch.md.
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <iostream>

#include <nlohmann/json.hpp>

#include "cli/commands.hpp"
#include "common/parallel.hpp"
#include "common/temp_files.hpp"
#include "promanim/batch.hpp"
#include "promanim/error.hpp"

namespace promanim::cli {

namespace {

using json = nlohmann::json;

struct BatchCliOptions {
    std::vector<std::string> inputs;
    std::string rig, profile, output, shard = "1/1", report_dir;
    unsigned jobs = 0;
    std::uint64_t seed = 0;
    double fps = 0.0;
    bool fail_fast = false, skip_existing = false, force = false, no_manifest = false, reports = false;
    bool allow_links_outside_rig = false, report_media = false;
    bool machine_readable = false, quiet = false, list = false;
    OutputChoiceOptions choices;
    CLI::Option* jobs_opt = nullptr;
    CLI::Option* seed_opt = nullptr;
    CLI::Option* fps_opt = nullptr;
};

std::string clock_text(double seconds) {
    const long s = std::lround(std::max(0.0, seconds));
    char buf[32];
    if (s >= 3600) std::snprintf(buf, sizeof buf, "%ld:%02ld:%02ld", s / 3600, s / 60 % 60, s % 60);
    else std::snprintf(buf, sizeof buf, "%02ld:%02ld", s / 60, s % 60);
    return buf;
}

const char* status_name(JobStatus s) {
    switch (s) {
    case JobStatus::Succeeded: return "done";
    case JobStatus::UpToDate: return "up-to-date";
    case JobStatus::Exists: return "exists";
    case JobStatus::Failed: return "failed";
    case JobStatus::NotRun: return "not-run";
    }
    return "not-run";
}

// Turns the runner's events into a progress bar (terminal), plain lines (log file), JSON lines
// (--machine-readable) or nothing (--quiet). Called with the runner's observer lock held.
class Progress {
public:
    enum class Style { Bar, Lines, Json, Quiet };

    Progress(Style style, const std::vector<BatchJob>& jobs) : style_(style), jobs_(jobs), start_(now()) {}

    void start(unsigned workers, const std::string& shard, std::size_t manifest_jobs) {
        if (style_ == Style::Json)
            emit({{"type", "start"}, {"jobs", jobs_.size()}, {"workers", workers}, {"shard", shard},
                  {"manifest_jobs", manifest_jobs}});
        else if (style_ == Style::Lines)
            std::cerr << "promanim: batch of " << jobs_.size() << " jobs on " << workers << " threads (shard " << shard
                      << ")\n";
        else if (style_ == Style::Bar)
            draw();
    }

    void on_event(const BatchEvent& e) {
        const BatchJob& job = jobs_[e.position];
        if (e.type == BatchEvent::Type::JobStart) {
            ++running_;
            if (style_ == Style::Bar) draw();
            return;
        }
        if (e.type == BatchEvent::Type::Warning) {
            if (style_ == Style::Json) {
                emit({{"type", "warning"}, {"job", job.index}, {"source", job.source},
                      {"output", job.request.output.string()}, {"message", e.message}});
            } else if (style_ != Style::Quiet) {
                clear_bar();
                std::cerr << "promanim: warning: " << job.request.output.string() << ": " << e.message << "\n";
                if (style_ == Style::Bar) draw();
            }
            return;
        }
        --running_;
        ++done_;
        const JobResult& r = *e.result;
        if (r.status == JobStatus::Failed) ++failed_;
        const double elapsed = seconds();
        if (style_ == Style::Json) {
            if (r.status == JobStatus::Failed)
                emit({{"type", "failure"}, {"job", job.index}, {"source", job.source},
                      {"audio", job.request.audio.string()}, {"output", job.request.output.string()},
                      {"kind", to_string(r.kind)}, {"exit_code", exit_code(r.kind)}, {"reason", r.reason},
                      {"seconds", r.seconds}});
            else {
                json event{{"type", "success"}, {"job", job.index}, {"source", job.source},
                           {"audio", job.request.audio.string()}, {"output", job.request.output.string()},
                           {"status", status_name(r.status)}, {"seconds", r.seconds}};
                if (r.status == JobStatus::Succeeded) {
                    event["audio_s"] = r.report.audio_s;
                    event["vowels"] = r.report.vowels;
                    event["keys"] = r.report.keys_after;
                }
                emit(event);
            }
            emit({{"type", "progress"}, {"done", done_}, {"total", jobs_.size()}, {"failed", failed_},
                  {"value", jobs_.empty() ? 1.0 : double(done_) / double(jobs_.size())}, {"elapsed_s", elapsed},
                  {"eta_s", eta()}});
        } else if (style_ == Style::Lines) {
            std::cerr << "promanim: [" << done_ << "/" << jobs_.size() << "] ";
            if (r.status == JobStatus::Failed)
                std::cerr << "failed: " << job.source << ": " << r.reason << "\n";
            else if (r.status == JobStatus::Succeeded)
                std::cerr << "wrote " << job.request.output.string() << " (" << format_seconds(r.report.audio_s)
                          << " s audio in " << format_seconds(r.seconds) << " s)\n";
            else
                std::cerr << (r.status == JobStatus::UpToDate ? "up to date: " : "exists, skipped: ")
                          << job.request.output.string() << "\n";
        } else if (style_ == Style::Bar) {
            if (r.status == JobStatus::Failed) {
                clear_bar();
                std::cerr << "promanim: failed: " << job.source << ": " << r.reason << "\n";
            }
            draw();
        }
    }

    void finish() {
        if (style_ == Style::Bar) {
            draw();
            std::cerr << "\n";
        }
    }

    double seconds() const { return std::chrono::duration<double>(now() - start_).count(); }

    void emit(const json& event) const { std::cerr << event.dump() << "\n" << std::flush; }

private:
    static std::chrono::steady_clock::time_point now() { return std::chrono::steady_clock::now(); }

    double eta() const {
        if (done_ == 0) return 0.0;
        return seconds() / double(done_) * double(jobs_.size() - done_);
    }

    void clear_bar() const {
        if (style_ == Style::Bar) std::cerr << "\r\x1b[K";
    }

    void draw() const {
        constexpr int kWidth = 28;
        const std::size_t total = std::max<std::size_t>(1, jobs_.size());
        const int filled = static_cast<int>(kWidth * done_ / total);
        std::string bar(static_cast<std::size_t>(filled), '#');
        bar.append(static_cast<std::size_t>(kWidth - filled), '.');
        std::cerr << "\r\x1b[K[" << bar << "] " << done_ << "/" << jobs_.size() << " files";
        if (failed_) std::cerr << ", " << failed_ << " failed";
        std::cerr << ", " << running_ << " running, " << clock_text(seconds()) << " elapsed";
        if (done_ > 0 && done_ < jobs_.size()) std::cerr << ", ETA " << clock_text(eta());
        std::cerr << std::flush;
    }

    Style style_;
    const std::vector<BatchJob>& jobs_;
    std::chrono::steady_clock::time_point start_;
    std::size_t done_ = 0, failed_ = 0, running_ = 0;
};

int batch(const BatchCliOptions& o) {
    if (o.inputs.empty())
        throw Error(ErrorKind::Usage, "batch needs a manifest (jobs.csv, jobs.jsonl) or audio files (see --help)");
    JobDefaults defaults;
    if (!o.rig.empty()) defaults.rig = o.rig;
    if (!o.profile.empty()) defaults.profile = o.profile;
    if (o.seed_opt->count()) defaults.seed = o.seed;
    if (o.fps_opt->count()) defaults.fps = o.fps;
    if (!o.report_dir.empty()) defaults.report_dir = o.report_dir;
    defaults.report_beside_output = o.reports;
    defaults.choices = output_choices(o.choices);

    const bool manifest = o.inputs.size() == 1 && is_manifest_path(o.inputs[0]);
    std::vector<BatchJob> all;
    if (manifest) {
        if (!o.output.empty())
            throw Error(ErrorKind::Usage, "-o is for a list of audio files; a manifest names each job's output");
        all = read_manifest(o.inputs[0], defaults);
    } else {
        for (const std::string& in : o.inputs)
            if (is_manifest_path(in))
                throw Error(ErrorKind::Usage, in + ": give one manifest on its own, not mixed with audio files");
        if (o.output.empty()) throw Error(ErrorKind::Usage, "a batch of audio files needs -o OUTPUT_FOLDER");
        const std::filesystem::path out_dir(o.output);
        std::error_code ec;
        if (std::filesystem::exists(out_dir, ec) && !std::filesystem::is_directory(out_dir, ec))
            throw Error(ErrorKind::Usage, o.output + ": -o names a folder for a batch, and this is a file");
        std::vector<std::filesystem::path> audio(o.inputs.begin(), o.inputs.end());
        all = jobs_from_audio_files(audio, out_dir, defaults);
    }
    bool any_report = false;
    for (BatchJob& job : all) {
        job.request.rig_limits.allow_links_outside_folder = o.allow_links_outside_rig;
        job.request.report_media = o.report_media && job.request.report_out;
        any_report = any_report || job.request.report_out;
    }
    if (o.report_media && !any_report)
        throw Error(ErrorKind::Usage, "--report-media makes the review pages watchable: it needs --reports, --report-dir "
                                      "or a report column");
    // Over the whole list, so every shard of a cluster run agrees on it.
    check_distinct_outputs(all);
    const Shard shard = parse_shard(o.shard);
    const std::vector<BatchJob> jobs = select_shard(all, shard);
    const std::string shard_text = std::to_string(shard.index) + "/" + std::to_string(shard.count);

    if (o.list) {
        for (const BatchJob& job : jobs)
            std::cout << job.index << "\t" << job.request.audio.string() << "\t" << job.request.output.string() << "\n";
        return 0;
    }

    BatchOptions options;
    options.workers = o.jobs_opt->count() ? o.jobs : available_cpus();
    // Each running job may hold two temporary files in the interrupt-cleanup registry (output and a
    // side-car); more threads than the registry can serve would make writes fail.
    const unsigned max_workers = static_cast<unsigned>(kMaxTempFiles / 2);
    const bool capped = options.workers > max_workers;
    options.workers = std::max(1u, std::min(options.workers, max_workers));
    options.fail_fast = o.fail_fast;
    options.skip_existing = o.skip_existing;
    options.check_up_to_date = !o.force;
    options.write_sidecar = !o.no_manifest;

    Progress::Style style = o.machine_readable ? Progress::Style::Json
                            : o.quiet          ? Progress::Style::Quiet
                            : ::isatty(2)      ? Progress::Style::Bar
                                               : Progress::Style::Lines;
    Progress progress(style, jobs);
    const unsigned workers = std::max(1u, std::min<unsigned>(options.workers, static_cast<unsigned>(std::max<std::size_t>(1, jobs.size()))));
    if (capped) {
        const std::string w = "--jobs is capped at " + std::to_string(max_workers) + " threads per process; run more "
                              "processes with --shard to use more cores";
        if (style == Progress::Style::Json) progress.emit({{"type", "warning"}, {"message", w}});
        else if (style != Progress::Style::Quiet) std::cerr << "promanim: warning: " << w << "\n";
    }
    progress.start(workers, shard_text, all.size());
    const std::vector<JobResult> results =
        run_batch(jobs, options, [&](const BatchEvent& e) { progress.on_event(e); });
    progress.finish();

    std::size_t counts[5] = {0, 0, 0, 0, 0};
    for (const JobResult& r : results) ++counts[static_cast<int>(r.status)];
    const std::size_t not_run = counts[int(JobStatus::NotRun)], ok = counts[int(JobStatus::Succeeded)],
                      up_to_date = counts[int(JobStatus::UpToDate)], exists = counts[int(JobStatus::Exists)],
                      failed = counts[int(JobStatus::Failed)];
    const double elapsed = progress.seconds();
    if (style == Progress::Style::Json) {
        progress.emit({{"type", "done"}, {"jobs", jobs.size()}, {"succeeded", ok}, {"up_to_date", up_to_date},
                       {"skipped", exists}, {"failed", failed}, {"not_run", not_run}, {"elapsed_s", elapsed},
                       {"exit_code", failed || not_run ? 1 : 0}});
    } else {
        // The failures are listed even with --quiet: they are the errors.
        for (std::size_t i = 0; i < jobs.size(); ++i)
            if (results[i].status == JobStatus::Failed)
                std::cerr << "promanim: failed: " << jobs[i].source << " (" << jobs[i].request.audio.string() << " -> "
                          << jobs[i].request.output.string() << "): " << results[i].reason << "\n";
        if (not_run)
            std::cerr << "promanim: " << not_run << " jobs not run: --fail-fast stopped the batch after a failure\n";
        if (!o.quiet) {
            std::cout << "batch: " << jobs.size() << " jobs: " << ok << " done, " << up_to_date << " up to date, "
                      << exists << " skipped (exist), " << failed << " failed";
            if (not_run) std::cout << ", " << not_run << " not run";
            std::cout << " in " << format_seconds(elapsed) << " s";
            if (elapsed > 0 && jobs.size()) std::cout << " (" << format_seconds(double(jobs.size()) / elapsed) << " files/s)";
            std::cout << "\n";
        }
    }
    return failed || not_run ? 1 : 0;
}

}  // namespace

Command add_batch_command(CLI::App& root) {
    auto* app = root.add_subcommand(
        "batch", "run many jobs: a manifest (.csv or .jsonl, docs/batch.md) or audio files into an output folder");
    app->footer(
        "Exit codes: 0 every job succeeded (or was up to date), 1 some job failed or was not run, 2 usage "
        "(bad option, bad manifest row).\n"
        "Examples:\n"
        "  promanim batch jobs.csv --jobs 4\n"
        "  promanim batch ep01.wav ep02.wav --rig char.glb --profile p.json -o out/\n"
        "  promanim batch jobs.csv --shard ${SLURM_ARRAY_TASK_ID}/${SLURM_ARRAY_TASK_COUNT}");
    auto o = std::make_shared<BatchCliOptions>();
    app->add_option("inputs", o->inputs, "one manifest (.csv, .jsonl) or audio files")->required();
    app->add_option("--rig", o->rig, "rig for every job (a manifest's rig column overrides it)");
    app->add_option("--profile", o->profile, "profile for every job (a manifest's profile column overrides it)");
    app->add_option("-o,--output", o->output, "output folder for a list of audio files (created; names STEM.glb)");
    o->jobs_opt = app->add_option("-j,--jobs", o->jobs, "jobs at once (default: the CPUs this process may use)")
                      ->check(CLI::Range(1u, 1024u));
    app->add_flag("--fail-fast", o->fail_fast, "after a failure, start no new job");
    app->add_flag("--allow-links-outside-rig", o->allow_links_outside_rig, "read buffers and images that symbolic links in the rig's folder lead outside it (refused by default)");
    app->add_flag("--skip-existing", o->skip_existing, "skip every job whose output exists, without checking it");
    app->add_flag("--force", o->force, "redo jobs whose output is up to date (see docs/batch.md)");
    app->add_flag("--no-manifest", o->no_manifest, "write no OUT.promanim.json side-car (disables up-to-date checks)");
    app->add_option("--shard", o->shard, "run the I-th of N slices of the job list: job k goes to shard (k mod N)+1")
        ->default_str("1/1");
    app->add_flag("--reports", o->reports, "write a review page OUT_STEM.report.html beside each output");
    app->add_option("--report-dir", o->report_dir, "write a review page per job into this folder (STEM.report.html)");
    app->add_flag("--report-media", o->report_media,
                  "make the review pages watchable: embed each job's audio and output (play, seek, a 3D panel)");
    o->seed_opt = app->add_option("--seed", o->seed, "seed for jobs whose row gives none (default: the profile's)");
    o->fps_opt = app->add_option("--fps", o->fps, "bake rate for jobs whose row gives none")->check(CLI::Range(1.0, 240.0));
    add_output_choice_options(*app, o->choices);
    app->add_flag("--machine-readable", o->machine_readable,
                  "one JSON event per line on stderr: start, progress, warning, success, failure, done");
    app->add_flag("-q,--quiet", o->quiet, "print nothing but the failed jobs");
    app->add_flag("--list", o->list, "print the jobs of this shard (index, audio, output) and exit");
    return {app, [o] { return batch(*o); }};
}

}  // namespace promanim::cli
