// Batch manifests (docs/batch.md "Manifest"): CSV with a header row or JSON Lines, one job per row,
// relative paths resolved against the manifest's folder; and the shorthand list of audio files.
#include <charconv>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include <nlohmann/json.hpp>

#include "promanim/batch.hpp"
#include "promanim/error.hpp"

namespace promanim {

namespace {

using json = nlohmann::json;

constexpr const char* kKeys[] = {"audio", "rig", "profile", "output", "seed", "fps", "max_audio_s", "report", "transcript"};

bool known_key(const std::string& key) {
    for (const char* k : kKeys)
        if (key == k) return true;
    return false;
}

std::string key_list() {
    std::string out;
    for (const char* k : kKeys) out += (out.empty() ? "" : ", ") + std::string(k);
    return out;
}

[[noreturn]] void fail_row(const std::string& where, const std::string& what) {
    throw Error(ErrorKind::Usage, where + ": " + what);
}

std::filesystem::path resolve(const std::filesystem::path& base, const std::string& value) {
    std::filesystem::path p(value);
    if (p.is_relative() && !base.empty()) p = base / p;
    return p.lexically_normal();
}

std::filesystem::path report_for(const std::filesystem::path& output, const JobDefaults& defaults) {
    const std::string name = output.stem().string() + ".report.html";
    if (defaults.report_dir) return *defaults.report_dir / name;
    return output.parent_path() / name;
}

// One row as key -> text (CSV cells, or JSON values turned to text with their type checked).
using Row = std::map<std::string, std::string>;

BatchJob make_job(const Row& row, std::size_t index, const std::string& where, const std::filesystem::path& base,
                  const JobDefaults& defaults) {
    BatchJob job;
    job.index = index;
    job.source = where;
    RunRequest& r = job.request;
    auto get = [&](const char* key) -> std::optional<std::string> {
        const auto it = row.find(key);
        if (it == row.end() || it->second.empty()) return std::nullopt;
        return it->second;
    };
    const auto audio = get("audio");
    const auto output = get("output");
    if (!audio) fail_row(where, "no audio: every row needs the audio file");
    if (!output) fail_row(where, "no output: every row needs the output file (.glb, .gltf or .vrm)");
    r.audio = resolve(base, *audio);
    r.output = resolve(base, *output);
    if (const auto rig = get("rig")) r.rig = resolve(base, *rig);
    else if (defaults.rig) r.rig = *defaults.rig;
    else fail_row(where, "no rig: give a rig column or --rig");
    if (const auto profile = get("profile")) r.profile = resolve(base, *profile);
    else if (defaults.profile) r.profile = *defaults.profile;
    else fail_row(where, "no profile: give a profile column or --profile");

    if (const auto seed = get("seed")) {
        std::uint64_t value = 0;
        const auto [end, ec] = std::from_chars(seed->data(), seed->data() + seed->size(), value);
        if (ec != std::errc() || end != seed->data() + seed->size())
            fail_row(where, "seed \"" + *seed + "\" is not a non-negative integer");
        r.seed = value;
    } else {
        r.seed = defaults.seed;
    }
    auto number = [&](const char* key, double lo, double hi) -> std::optional<double> {
        const auto text = get(key);
        if (!text) return std::nullopt;
        double value = 0.0;
        const auto [end, ec] = std::from_chars(text->data(), text->data() + text->size(), value);
        if (ec != std::errc() || end != text->data() + text->size())
            fail_row(where, std::string(key) + " \"" + *text + "\" is not a number");
        if (!(value >= lo && value <= hi))
            fail_row(where, std::string(key) + " " + *text + " is out of range [" + std::to_string(int(lo)) + ", " +
                                std::to_string(int(hi)) + "]");
        return value;
    };
    r.fps = number("fps", 1.0, 240.0);
    if (!r.fps) r.fps = defaults.fps;
    r.max_audio_s = number("max_audio_s", 1e-3, 1e9);
    r.choices = defaults.choices;
    // What is said in the audio: the transcript lip sync (docs/batch.md); its file is checked when the job runs.
    if (const auto transcript = get("transcript")) r.transcript = resolve(base, *transcript);
    if (const auto report = get("report")) r.report_out = resolve(base, *report);
    else if (defaults.report_dir || defaults.report_beside_output) r.report_out = report_for(r.output, defaults);
    return job;
}

// RFC 4180 records: fields separated by commas, optionally quoted ("" is a quote inside quotes);
// a quoted field may hold commas and line breaks. Returns each record with the line it starts on.
std::vector<std::pair<std::size_t, std::vector<std::string>>> parse_csv(const std::string& text,
                                                                        const std::string& name) {
    std::vector<std::pair<std::size_t, std::vector<std::string>>> records;
    std::vector<std::string> fields;
    std::string field;
    bool quoted = false, field_was_quoted = false, any = false;
    std::size_t line = 1, record_line = 1;
    std::size_t i = 0;
    if (text.rfind("\xEF\xBB\xBF", 0) == 0) i = 3;  // a spreadsheet's UTF-8 byte order mark
    auto end_record = [&] {
        fields.push_back(field);
        field.clear();
        field_was_quoted = false;
        // A blank line is no record.
        if (any || fields.size() > 1 || !fields[0].empty()) records.emplace_back(record_line, fields);
        fields.clear();
        any = false;
    };
    for (; i < text.size(); ++i) {
        const char c = text[i];
        if (quoted) {
            if (c == '"') {
                if (i + 1 < text.size() && text[i + 1] == '"') {
                    field.push_back('"');
                    ++i;
                } else {
                    quoted = false;
                }
            } else {
                if (c == '\n') ++line;
                field.push_back(c);
            }
            continue;
        }
        if (c == '"') {
            if (!field.empty() || field_was_quoted)
                throw Error(ErrorKind::Usage, name + " line " + std::to_string(line) +
                                                  ": a quote inside an unquoted field; quote the whole field and "
                                                  "write a quote as \"\"");
            quoted = field_was_quoted = any = true;
        } else if (c == ',') {
            fields.push_back(field);
            field.clear();
            field_was_quoted = false;
            any = true;
        } else if (c == '\r' && i + 1 < text.size() && text[i + 1] == '\n') {
            // CRLF: the \n ends the record
        } else if (c == '\n') {
            end_record();
            record_line = ++line;
        } else {
            if (field_was_quoted)
                throw Error(ErrorKind::Usage, name + " line " + std::to_string(line) +
                                                  ": text after a closing quote; quote the whole field");
            field.push_back(c);
        }
    }
    if (quoted) throw Error(ErrorKind::Usage, name + " line " + std::to_string(record_line) + ": a quote is never closed");
    if (!field.empty() || !fields.empty() || any) end_record();
    return records;
}

std::string trim(const std::string& s) {
    const auto b = s.find_first_not_of(" \t");
    if (b == std::string::npos) return "";
    const auto e = s.find_last_not_of(" \t");
    return s.substr(b, e - b + 1);
}

}  // namespace

bool is_manifest_path(const std::filesystem::path& path) {
    std::string ext = path.extension().string();
    for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    return ext == ".csv" || ext == ".jsonl" || ext == ".ndjson";
}

std::vector<BatchJob> parse_manifest(const std::string& text, ManifestFormat format, const std::string& name,
                                     const std::filesystem::path& base, const JobDefaults& defaults) {
    std::vector<BatchJob> jobs;
    if (format == ManifestFormat::Csv) {
        const auto records = parse_csv(text, name);
        if (records.empty()) throw Error(ErrorKind::Usage, name + ": empty manifest; the first line names the columns");
        std::vector<std::string> header;
        std::set<std::string> seen;
        for (const std::string& cell : records[0].second) {
            const std::string key = trim(cell);
            if (!known_key(key))
                throw Error(ErrorKind::Usage, name + " line 1: unknown column \"" + key + "\"; columns are " + key_list());
            if (!seen.insert(key).second)
                throw Error(ErrorKind::Usage, name + " line 1: column \"" + key + "\" appears twice");
            header.push_back(key);
        }
        for (std::size_t r = 1; r < records.size(); ++r) {
            const auto& [line, cells] = records[r];
            const std::string where = name + " line " + std::to_string(line) + " (row " + std::to_string(r) + ")";
            if (cells.size() != header.size())
                fail_row(where, "has " + std::to_string(cells.size()) + " fields but the header has " +
                                    std::to_string(header.size()) + " (quote fields that contain commas)");
            Row row;
            for (std::size_t c = 0; c < header.size(); ++c) row[header[c]] = trim(cells[c]);
            jobs.push_back(make_job(row, jobs.size(), where, base, defaults));
        }
    } else {
        std::istringstream in(text);
        std::string line_text;
        std::size_t line = 0;
        while (std::getline(in, line_text)) {
            ++line;
            if (!line_text.empty() && line_text.back() == '\r') line_text.pop_back();
            const std::string t = trim(line_text);
            if (t.empty() || t[0] == '#') continue;
            const std::string where = name + " line " + std::to_string(line);
            json object;
            try {
                object = json::parse(t);
            } catch (const json::parse_error& e) {
                fail_row(where, std::string("not JSON: ") + e.what());
            }
            if (!object.is_object()) fail_row(where, "is not a JSON object");
            Row row;
            for (const auto& [key, value] : object.items()) {
                if (!known_key(key)) fail_row(where, "unknown key \"" + key + "\"; keys are " + key_list());
                if (value.is_string()) {
                    row[key] = value.get<std::string>();
                } else if (value.is_number_unsigned() && key == "seed") {
                    row[key] = std::to_string(value.get<std::uint64_t>());
                } else if (value.is_number() && (key == "fps" || key == "max_audio_s")) {
                    row[key] = value.dump();
                } else if (value.is_null()) {
                    // null: as if absent
                } else {
                    fail_row(where, "\"" + key + "\" has the wrong type (" + value.type_name() + ")");
                }
            }
            jobs.push_back(make_job(row, jobs.size(), where, base, defaults));
        }
    }
    if (jobs.empty()) throw Error(ErrorKind::Usage, name + ": the manifest lists no jobs");
    return jobs;
}

std::vector<BatchJob> read_manifest(const std::filesystem::path& manifest, const JobDefaults& defaults) {
    if (!is_manifest_path(manifest))
        throw Error(ErrorKind::Usage, manifest.string() + ": a manifest ends in .csv, .jsonl or .ndjson");
    std::ifstream in(manifest, std::ios::binary);
    if (!in) throw Error(ErrorKind::Usage, manifest.string() + ": cannot open the manifest");
    std::ostringstream text;
    text << in.rdbuf();
    const std::string ext = manifest.extension().string();
    const ManifestFormat format = (ext == ".csv" || ext == ".CSV") ? ManifestFormat::Csv : ManifestFormat::Jsonl;
    return parse_manifest(text.str(), format, manifest.string(), manifest.parent_path(), defaults);
}

std::vector<BatchJob> jobs_from_audio_files(const std::vector<std::filesystem::path>& audio,
                                            const std::filesystem::path& output_dir, const JobDefaults& defaults) {
    if (!defaults.rig || !defaults.profile)
        throw Error(ErrorKind::Usage, "a batch of audio files needs --rig and --profile (or use a manifest)");
    std::vector<BatchJob> jobs;
    for (std::size_t i = 0; i < audio.size(); ++i) {
        Row row{{"audio", audio[i].string()}, {"output", (output_dir / (audio[i].stem().string() + ".glb")).string()}};
        jobs.push_back(make_job(row, i, "argument " + std::to_string(i + 1) + " (" + audio[i].string() + ")", {}, defaults));
    }
    return jobs;
}

void check_distinct_outputs(const std::vector<BatchJob>& jobs) {
    std::map<std::filesystem::path, const BatchJob*> written;
    for (const BatchJob& job : jobs) {
        std::vector<std::filesystem::path> outs{job.request.output, sidecar_path(job.request.output)};
        if (job.request.report_out) outs.push_back(*job.request.report_out);
        for (const auto& out : outs) {
            const auto [it, inserted] = written.emplace(out, &job);
            if (!inserted && it->second != &job)
                throw Error(ErrorKind::Usage, job.source + ": writes " + out.string() + ", as " + it->second->source +
                                                  " does; give each job its own output");
        }
    }
    for (const BatchJob& job : jobs)
        for (const auto* input : {&job.request.audio, &job.request.rig, &job.request.profile})
            if (const auto it = written.find(input->lexically_normal()); it != written.end())
                throw Error(ErrorKind::Usage, it->second->source + ": its output " + input->string() +
                                                  " is an input of " + job.source);
}

Shard parse_shard(const std::string& text) {
    const auto slash = text.find('/');
    Shard s;
    auto parse = [&](const std::string& part, std::size_t& out) {
        const auto [end, ec] = std::from_chars(part.data(), part.data() + part.size(), out);
        return ec == std::errc() && end == part.data() + part.size() && !part.empty();
    };
    if (slash == std::string::npos || !parse(text.substr(0, slash), s.index) || !parse(text.substr(slash + 1), s.count) ||
        s.count == 0 || s.index == 0 || s.index > s.count)
        throw Error(ErrorKind::Usage, "--shard \"" + text + "\": expected I/N with 1 <= I <= N, e.g. --shard 2/8");
    return s;
}

bool in_shard(std::size_t job_index, const Shard& shard) { return job_index % shard.count + 1 == shard.index; }

std::vector<BatchJob> select_shard(const std::vector<BatchJob>& jobs, const Shard& shard) {
    std::vector<BatchJob> out;
    for (const BatchJob& job : jobs)
        if (in_shard(job.index, shard)) out.push_back(job);
    return out;
}

}  // namespace promanim
