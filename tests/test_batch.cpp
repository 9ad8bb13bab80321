// Batch production (docs/batch.md): manifests, shards, SHA-256, side-cars, the runner through the CLI,
// and the review page: its vowel marks, and what the watchable page (--report-media) embeds.
#include <catch2/catch.hpp>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <fstream>
#include <functional>
#include <mutex>
#include <set>
#include <stdexcept>

#include <nlohmann/json.hpp>
#include <zlib.h>

#include "common/parallel.hpp"
#include "promanim/audio.hpp"
#include "promanim/batch.hpp"
#include "promanim/error.hpp"
#include "promanim/report.hpp"
#include "test_support.hpp"

using namespace promanim;
namespace fs = std::filesystem;

namespace {

JobDefaults rig_and_profile() {
    JobDefaults d;
    d.rig = "/r/char.glb";
    d.profile = "/r/p.json";
    return d;
}

std::string usage_error(const std::string& text, ManifestFormat format, const JobDefaults& defaults = rig_and_profile()) {
    try {
        parse_manifest(text, format, "jobs", "/m", defaults);
    } catch (const Error& e) {
        CHECK(e.kind() == ErrorKind::Usage);
        return e.what();
    }
    FAIL("no error for: " << text);
    return {};
}

// A voiced buzz between silences, pitch and length varied per file so the outputs differ.
fs::path write_speechlike(const fs::path& path, double f0, double seconds) {
    const std::size_t n = static_cast<std::size_t>(16000 * seconds);
    std::vector<float> s(n, 0.0f);
    for (std::size_t i = 8000; i + 8000 < n; ++i)
        s[i] = 0.3f * static_cast<float>(std::sin(2 * M_PI * f0 * double(i) / 16000.0) *
                                         (0.6 + 0.4 * std::sin(2 * M_PI * 4.0 * double(i) / 16000.0)));
    test::write_wav_pcm16(path, s, 16000);
    return path;
}

std::vector<std::string> batch_args(const std::vector<fs::path>& audio, const fs::path& out_dir) {
    std::vector<std::string> args{"batch"};
    for (const fs::path& a : audio) args.push_back(a.string());
    args.insert(args.end(), {"--rig", test::bundled_rig().string(), "--profile", test::bundled_profile().string(), "-o",
                             out_dir.string()});
    return args;
}

std::size_t count(const std::string& haystack, const std::string& needle) {
    std::size_t n = 0;
    for (std::size_t at = haystack.find(needle); at != std::string::npos; at = haystack.find(needle, at + 1)) ++n;
    return n;
}

}  // namespace

TEST_CASE("SHA-256 matches the FIPS 180-4 example vectors", "[batch]") {
    CHECK(sha256_hex("") == "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
    CHECK(sha256_hex("abc") == "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
    CHECK(sha256_hex("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq") ==
          "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
    CHECK(sha256_hex(std::string(1000000, 'a')) == "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
    // 55, 56 and 64 bytes sit on the padding boundaries.
    CHECK(sha256_hex(std::string(55, 'a')) == "9f4390f8d30c2dd92ec9f095b65e2b9ae9b0a925a5258e241c9f1e910f734318");
    CHECK(sha256_hex(std::string(56, 'a')) == "b35439a4ac6f0948b6d6f9e3c6af0f5f590ce20f1bde7090ef7970686ec6738a");
    CHECK(sha256_hex(std::string(64, 'a')) == "ffe054fe7ae0cb6dc65c3af9b61d5209f439851db43d0ba5997337df154668eb");
    // Fed in odd pieces, the same digest.
    const std::string text(1000, 'x');
    Sha256 h;
    for (std::size_t at = 0, step = 1; at < text.size(); at += step, step = step % 97 + 13)
        h.update(text.data() + at, std::min(step, text.size() - at));
    CHECK(h.hex_digest() == sha256_hex(text));

    test::TempDir dir("sha");
    test::write_text(dir / "abc.txt", "abc");
    CHECK(sha256_file(dir / "abc.txt") == sha256_hex("abc"));
    CHECK_THROWS_AS(sha256_file(dir / "missing"), Error);
}

TEST_CASE("CSV manifests: header, RFC 4180 quoting, relative paths, overrides", "[batch]") {
    const std::string csv =
        "\xEF\xBB\xBF" "audio,output,seed,fps,rig\r\n"
        "ep01.wav,out/ep01.glb,,,\r\n"
        "\"ep 02, take \"\"two\"\".wav\",/abs/ep02.glb,7,24,other.glb\r\n"
        "\r\n"
        "sub/../ep03.wav,\"out/multi\nline.glb\",18446744073709551615,60.5,\n";
    const auto jobs = parse_manifest(csv, ManifestFormat::Csv, "jobs.csv", "/m", rig_and_profile());
    REQUIRE(jobs.size() == 3);
    CHECK(jobs[0].index == 0);
    CHECK(jobs[0].request.audio == "/m/ep01.wav");
    CHECK(jobs[0].request.output == "/m/out/ep01.glb");
    CHECK(jobs[0].request.rig == "/r/char.glb");  // the default
    CHECK(jobs[0].request.profile == "/r/p.json");
    CHECK_FALSE(jobs[0].request.seed);
    CHECK_FALSE(jobs[0].request.fps);
    CHECK(jobs[1].request.audio == "/m/ep 02, take \"two\".wav");
    CHECK(jobs[1].request.output == "/abs/ep02.glb");
    CHECK(jobs[1].request.rig == "/m/other.glb");
    CHECK(jobs[1].request.seed == std::uint64_t{7});
    CHECK(jobs[1].request.fps == 24.0);
    CHECK(jobs[2].request.audio == "/m/ep03.wav");
    CHECK(jobs[2].request.output == "/m/out/multi\nline.glb");
    CHECK(jobs[2].request.seed == std::uint64_t{18446744073709551615u});
    CHECK(jobs[2].request.fps == 60.5);
    CHECK_THAT(jobs[1].source, Catch::Contains("jobs.csv line 3"));
    CHECK_THAT(jobs[2].source, Catch::Contains("line 5"));

    JobDefaults reports = rig_and_profile();
    reports.report_dir = "/reports";
    const auto with_reports = parse_manifest("audio,output\na.wav,x/a.glb\n", ManifestFormat::Csv, "j", "", reports);
    CHECK(with_reports[0].request.audio == "a.wav");  // no manifest folder: relative to the working folder
    CHECK(with_reports[0].request.report_out == fs::path("/reports/a.report.html"));
}

TEST_CASE("JSON Lines manifests", "[batch]") {
    const std::string jsonl = "# season 1\n"
                              "{\"audio\": \"a.wav\", \"output\": \"out/a.glb\", \"profile\": \"p2.json\", \"seed\": 3}\n"
                              "\n"
                              "{\"audio\": \"/x/b.wav\", \"output\": \"b.glb\", \"fps\": 25, \"report\": \"b.html\", \"seed\": null}\r\n";
    const auto jobs = parse_manifest(jsonl, ManifestFormat::Jsonl, "jobs.jsonl", "/m", rig_and_profile());
    REQUIRE(jobs.size() == 2);
    CHECK(jobs[0].request.audio == "/m/a.wav");
    CHECK(jobs[0].request.profile == "/m/p2.json");
    CHECK(jobs[0].request.seed == std::uint64_t{3});
    CHECK(jobs[1].index == 1);
    CHECK(jobs[1].request.audio == "/x/b.wav");
    CHECK(jobs[1].request.fps == 25.0);
    CHECK(jobs[1].request.report_out == fs::path("/m/b.html"));
    CHECK_FALSE(jobs[1].request.seed);
    CHECK_THAT(jobs[1].source, Catch::Contains("line 4"));
}

TEST_CASE("a bad manifest row is a usage error naming the row", "[batch]") {
    const ManifestFormat csv = ManifestFormat::Csv, jsonl = ManifestFormat::Jsonl;
    CHECK_THAT(usage_error("audio,output,speed\na,b,1\n", csv), Catch::Contains("line 1: unknown column \"speed\""));
    CHECK_THAT(usage_error("audio,output,audio\n", csv), Catch::Contains("appears twice"));
    CHECK_THAT(usage_error("audio,output\na.wav,b.glb\nc.wav,d,e\n", csv),
               Catch::Contains("jobs line 3 (row 2): has 3 fields but the header has 2"));
    CHECK_THAT(usage_error("audio,output\n,b.glb\n", csv), Catch::Contains("line 2 (row 1): no audio"));
    CHECK_THAT(usage_error("audio,output\na.wav,\n", csv), Catch::Contains("no output"));
    CHECK_THAT(usage_error("audio,output,seed\na.wav,b.glb,-1\n", csv), Catch::Contains("seed \"-1\""));
    CHECK_THAT(usage_error("audio,output,fps\na.wav,b.glb,1000\n", csv), Catch::Contains("fps 1000 is out of range"));
    CHECK_THAT(usage_error("audio,output,fps\na.wav,b.glb,3o\n", csv), Catch::Contains("is not a number"));
    CHECK_THAT(usage_error("audio,output\n\"a.wav,b.glb\n", csv), Catch::Contains("line 2: a quote is never closed"));
    CHECK_THAT(usage_error("audio,output\na\"b,c\n", csv), Catch::Contains("line 2: a quote inside an unquoted field"));
    CHECK_THAT(usage_error("audio,output\n", csv), Catch::Contains("lists no jobs"));
    CHECK_THAT(usage_error("audio,output\na.wav,b.glb\n", csv, JobDefaults{}), Catch::Contains("no rig"));
    CHECK_THAT(usage_error("{\"audio\": \"a\"}\n{\"audio\": \"a\", \"output\": \"b\",}\n", jsonl),
               Catch::Contains("jobs line 1: no output"));
    CHECK_THAT(usage_error("{\"audio\": \"a\", \"output\": \"b\"}\n{oops\n", jsonl), Catch::Contains("line 2: not JSON"));
    CHECK_THAT(usage_error("[1]\n", jsonl), Catch::Contains("line 1: is not a JSON object"));
    CHECK_THAT(usage_error("{\"audio\": 3, \"output\": \"b\"}\n", jsonl), Catch::Contains("\"audio\" has the wrong type"));
    CHECK_THAT(usage_error("{\"audio\": \"a\", \"output\": \"b\", \"sed\": 1}\n", jsonl), Catch::Contains("unknown key \"sed\""));
}

TEST_CASE("two jobs writing one file are refused", "[batch]") {
    auto jobs = parse_manifest("audio,output\na.wav,x.glb\nb.wav,y.glb\nc.wav,x.glb\n", ManifestFormat::Csv, "j.csv", "/m",
                               rig_and_profile());
    try {
        check_distinct_outputs(jobs);
        FAIL("no error");
    } catch (const Error& e) {
        CHECK(e.kind() == ErrorKind::Usage);
        CHECK_THAT(e.what(), Catch::Contains("line 4") && Catch::Contains("line 2") && Catch::Contains("x.glb"));
    }
    jobs = parse_manifest("audio,output\na.wav,x.glb\nx.glb,y.glb\n", ManifestFormat::Csv, "j.csv", "/m", rig_and_profile());
    CHECK_THROWS_WITH(check_distinct_outputs(jobs), Catch::Contains("is an input of"));
}

TEST_CASE("shards are stable, disjoint and complete", "[batch]") {
    CHECK(parse_shard("1/1").count == 1);
    CHECK(parse_shard("3/8").index == 3);
    CHECK(parse_shard("3/8").count == 8);
    for (const char* bad : {"0/4", "5/4", "1/0", "1", "a/b", "1/2/3", "/2", "2/", "-1/2", ""})
        CHECK_THROWS_AS(parse_shard(bad), Error);

    std::vector<BatchJob> jobs(23);
    for (std::size_t k = 0; k < jobs.size(); ++k) jobs[k].index = k;
    for (std::size_t n = 1; n <= 9; ++n) {
        std::multiset<std::size_t> seen;
        for (std::size_t i = 1; i <= n; ++i) {
            const auto slice = select_shard(jobs, {i, n});
            for (const BatchJob& j : slice) {
                seen.insert(j.index);
                CHECK(j.index % n + 1 == i);  // the documented rule, so shards agree across machines
            }
            // Balanced: shard sizes differ by at most one.
            CHECK(slice.size() >= jobs.size() / n);
            CHECK(slice.size() <= jobs.size() / n + 1);
        }
        CHECK(seen.size() == jobs.size());
        for (std::size_t k = 0; k < jobs.size(); ++k) CHECK(seen.count(k) == 1);
    }
}

TEST_CASE("batch: --jobs 1 and --jobs 2 write byte-identical outputs and honour up-to-date and --skip-existing", "[batch]") {
    test::TempDir dir("batch");
    const std::vector<fs::path> audio{write_speechlike(dir / "ep01.wav", 140, 2.5),
                                      write_speechlike(dir / "ep02.wav", 180, 3.0),
                                      write_speechlike(dir / "ep03.wav", 220, 2.0)};
    auto one = batch_args(audio, dir / "one");
    one.insert(one.end(), {"--jobs", "1"});
    const auto r1 = test::run_promanim(one);
    INFO(r1.err);
    REQUIRE(r1.exit_code == 0);
    CHECK_THAT(r1.out, Catch::Contains("3 jobs: 3 done"));
    auto two = batch_args(audio, dir / "two");
    two.insert(two.end(), {"--jobs", "2"});
    REQUIRE(test::run_promanim(two).exit_code == 0);
    for (const char* name : {"ep01.glb", "ep02.glb", "ep03.glb"}) {
        INFO(name);
        REQUIRE(fs::exists(dir / "one" / name));
        CHECK(test::read_text(dir / "one" / name) == test::read_text(dir / "two" / name));
    }
    CHECK(test::read_text(dir / "one" / "ep01.glb") != test::read_text(dir / "one" / "ep02.glb"));

    // The side-car names the inputs by hash and the output by hash.
    const auto side = nlohmann::json::parse(test::read_text(dir / "one" / "ep02.glb.promanim.json"));
    CHECK(side["inputs"]["audio"]["sha256"] == sha256_file(audio[1]));
    CHECK(side["inputs"]["rig"]["sha256"] == sha256_file(test::bundled_rig()));
    CHECK(side["profile_sha256"] == sha256_file(test::bundled_profile()));
    CHECK(side["output"]["sha256"] == sha256_file(dir / "one" / "ep02.glb"));
    CHECK(side["promanim_version"] == PROMANIM_VERSION);
    CHECK(side["counts"]["keys"].get<int>() > 0);
    CHECK(side["timings_s"]["total"].get<double>() > 0.0);

    // Run again: everything is up to date. A changed input (newer, different bytes) is redone.
    auto again = test::run_promanim(one);
    CHECK(again.exit_code == 0);
    CHECK_THAT(again.out, Catch::Contains("0 done, 3 up to date"));
    write_speechlike(audio[2], 230, 2.0);
    fs::last_write_time(audio[2], fs::last_write_time(dir / "one" / "ep03.glb") + std::chrono::seconds(2));
    again = test::run_promanim(one);
    CHECK_THAT(again.out, Catch::Contains("1 done, 2 up to date"));
    // A different seed is a different job.
    auto seeded = one;
    seeded.insert(seeded.end(), {"--seed", "5"});
    CHECK_THAT(test::run_promanim(seeded).out, Catch::Contains("3 done, 0 up to date"));
    // --skip-existing does not look inside.
    auto skip = one;
    skip.push_back("--skip-existing");
    again = test::run_promanim(skip);
    CHECK(again.exit_code == 0);
    CHECK_THAT(again.out, Catch::Contains("3 skipped (exist)"));
    // --no-manifest writes no side-car.
    auto bare = batch_args({audio[0]}, dir / "bare");
    bare.push_back("--no-manifest");
    REQUIRE(test::run_promanim(bare).exit_code == 0);
    CHECK(fs::exists(dir / "bare" / "ep01.glb"));
    CHECK_FALSE(fs::exists(dir / "bare" / "ep01.glb.promanim.json"));
}

TEST_CASE("batch: a failing job does not stop the others and gives exit 1 with a summary naming it", "[batch]") {
    test::TempDir dir("batchfail");
    write_speechlike(dir / "a.wav", 150, 2.0);
    write_speechlike(dir / "c.wav", 200, 2.0);
    test::write_text(dir / "b.wav", "not audio at all");
    test::write_text(dir / "jobs.csv", "audio,output,rig,profile\n"
                                       "a.wav,out/a.glb," + test::bundled_rig().string() + "," +
                                           test::bundled_profile().string() + "\n"
                                       "b.wav,out/b.glb,,\n"
                                       "c.wav,out/c.glb,,\n");
    std::vector<std::string> args{"batch", (dir / "jobs.csv").string(), "--rig", test::bundled_rig().string(),
                                  "--profile", test::bundled_profile().string(), "--jobs", "2"};
    const auto r = test::run_promanim(args);
    INFO(r.err);
    CHECK(r.exit_code == 1);
    CHECK(fs::exists(dir / "out" / "a.glb"));  // the manifest's out/ folder was created
    CHECK(fs::exists(dir / "out" / "c.glb"));
    CHECK_FALSE(fs::exists(dir / "out" / "b.glb"));
    CHECK_THAT(r.err, Catch::Contains("promanim: failed: " + (dir / "jobs.csv").string() + " line 3 (row 2)"));
    CHECK_THAT(r.err, Catch::Contains("b.wav"));
    CHECK_THAT(r.out, Catch::Contains("2 done") && Catch::Contains("1 failed"));

    // --fail-fast on one thread: job 2 fails, job 3 is never started.
    fs::remove_all(dir / "out");
    args.back() = "1";
    args.push_back("--fail-fast");
    const auto ff = test::run_promanim(args);
    CHECK(ff.exit_code == 1);
    CHECK(fs::exists(dir / "out" / "a.glb"));
    CHECK_FALSE(fs::exists(dir / "out" / "c.glb"));
    CHECK_THAT(ff.err, Catch::Contains("1 jobs not run"));

    // Usage problems stay exit code 2.
    test::write_text(dir / "bad.csv", "audio,output\nonly-one-field\n");
    const auto bad = test::run_promanim({"batch", (dir / "bad.csv").string(), "--rig", "x.glb", "--profile", "p.json"});
    CHECK(bad.exit_code == 2);
    CHECK_THAT(bad.err, Catch::Contains("bad.csv line 2 (row 1)"));
    CHECK(test::run_promanim({"batch", (dir / "jobs.csv").string(), "--shard", "3/2"}).exit_code == 2);
    CHECK(test::run_promanim({"batch", (dir / "a.wav").string(), "--rig", "x.glb", "--profile", "p.json"}).exit_code == 2);
}

TEST_CASE("batch: --machine-readable events are one JSON object per line", "[batch]") {
    test::TempDir dir("batchjson");
    const std::vector<fs::path> audio{write_speechlike(dir / "a.wav", 150, 2.0), dir / "missing.wav"};
    auto args = batch_args(audio, dir / "out");
    args.insert(args.end(), {"--machine-readable", "--jobs", "2"});
    const auto r = test::run_promanim(args);
    CHECK(r.exit_code == 1);
    CHECK(r.out.empty());
    std::map<std::string, int> types;
    std::istringstream lines(r.err);
    std::string line;
    while (std::getline(lines, line)) {
        INFO(line);
        nlohmann::json event;
        REQUIRE_NOTHROW(event = nlohmann::json::parse(line));
        REQUIRE(event.is_object());
        ++types[event.at("type").get<std::string>()];
        if (event["type"] == "failure") {
            CHECK(event["kind"] == "audio");
            CHECK(event["exit_code"] == 3);
            CHECK_THAT(event["reason"].get<std::string>(), Catch::Contains("missing.wav"));
        }
        if (event["type"] == "progress") CHECK(event["total"] == 2);
    }
    CHECK(types["start"] == 1);
    CHECK(types["success"] == 1);
    CHECK(types["failure"] == 1);
    CHECK(types["progress"] == 2);
    CHECK(types["done"] == 1);
}

TEST_CASE("batch: --shard and --list slice the job list the documented way", "[batch]") {
    test::TempDir dir("batchshard");
    std::vector<fs::path> audio;
    for (int i = 0; i < 5; ++i) audio.push_back(dir / ("f" + std::to_string(i) + ".wav"));
    auto args = batch_args(audio, dir / "out");
    args.insert(args.end(), {"--shard", "2/3", "--list"});
    const auto r = test::run_promanim(args);
    REQUIRE(r.exit_code == 0);
    CHECK(r.out == "1\t" + audio[1].string() + "\t" + (dir / "out" / "f1.glb").string() + "\n" + "4\t" +
                       audio[4].string() + "\t" + (dir / "out" / "f4.glb").string() + "\n");
}

TEST_CASE("the report page is self-contained with one vowel mark per vowel", "[batch]") {
    test::TempDir dir("report");
    const fs::path audio = write_speechlike(dir / "a.wav", 160, 4.0);
    const auto r = test::run_promanim({audio.string(), "--rig", test::bundled_rig().string(), "--profile",
                                       test::bundled_profile().string(), "-o", (dir / "a.glb").string(), "--tags-out",
                                       (dir / "a.tags.json").string(), "--report", (dir / "a.html").string()});
    INFO(r.err);
    REQUIRE(r.exit_code == 0);
    const std::string html = test::read_text(dir / "a.html");
    const auto tags = nlohmann::json::parse(test::read_text(dir / "a.tags.json"));
    REQUIRE(tags.contains("vowels"));
    CHECK(tags["vowels"].size() > 0);
    CHECK(count(html, "class=\"vowel-mark\"") == tags["vowels"].size());
    CHECK(count(html, "class=\"clip-mark\"") > 0);
    CHECK_THAT(html, Catch::Contains("not embedded"));
    // Self-contained: nothing is fetched.
    CHECK(html.find("src=") == std::string::npos);
    CHECK(html.find("href=") == std::string::npos);
    CHECK(html.find("http://") == html.find("http://www.w3.org/2000/svg"));
    CHECK(html.find("https://") == std::string::npos);
    // The report is an output like the others: refused when it is an input.
    const auto clash = test::run_promanim({audio.string(), "--rig", test::bundled_rig().string(), "--profile",
                                           test::bundled_profile().string(), "-o", (dir / "b.glb").string(), "--report",
                                           audio.string()});
    CHECK(clash.exit_code == 6);
}

namespace {

// Standard base64 back to bytes, written here rather than taken from promanim (which wrote it).
std::string from_base64(const std::string& text) {
    std::string out;
    std::uint32_t bits = 0;
    int count = 0;
    for (char c : text) {
        int v = c >= 'A' && c <= 'Z' ? c - 'A' : c >= 'a' && c <= 'z' ? c - 'a' + 26 : c >= '0' && c <= '9' ? c - '0' + 52
              : c == '+' ? 62 : c == '/' ? 63 : -1;
        if (v < 0) continue;  // padding
        bits = (bits << 6) | static_cast<std::uint32_t>(v);
        if ((count += 6) >= 8) {
            count -= 8;
            out.push_back(static_cast<char>((bits >> count) & 0xFFu));
        }
    }
    return out;
}

// The text between `start` (its first occurrence) and the next `end`; empty when absent.
std::string between(const std::string& text, const std::string& start, const std::string& end) {
    const std::size_t a = text.find(start);
    if (a == std::string::npos) return {};
    const std::size_t b = text.find(end, a + start.size());
    return b == std::string::npos ? std::string() : text.substr(a + start.size(), b - a - start.size());
}

// The page's model: base64 of its zlib stream (data-encoding="deflate"), inflated.
std::string embedded_model(const std::string& html) {
    const std::size_t tag = html.find("<script type=\"application/octet-stream\" id=\"model\"");
    if (tag == std::string::npos) return {};
    const std::size_t open = html.find('>', tag), close = html.find("</script>", tag);
    if (html.substr(tag, open - tag).find("data-encoding=\"deflate\"") == std::string::npos) return {};
    const std::string packed = from_base64(html.substr(open + 1, close - open - 1));
    z_stream z{};
    if (inflateInit(&z) != Z_OK) return {};
    std::string out;
    char chunk[65536];
    z.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(packed.data()));
    z.avail_in = static_cast<uInt>(packed.size());
    int status = Z_OK;
    while (status == Z_OK) {
        z.next_out = reinterpret_cast<Bytef*>(chunk);
        z.avail_out = sizeof chunk;
        status = inflate(&z, Z_NO_FLUSH);
        out.append(chunk, sizeof chunk - z.avail_out);
    }
    inflateEnd(&z);
    return status == Z_STREAM_END ? out : std::string();
}

// RMS per 20 ms frame at 16 kHz.
std::vector<double> frame_rms(const std::vector<float>& s) {
    std::vector<double> out;
    for (std::size_t i = 0; i + 320 <= s.size(); i += 320) {
        double sum = 0;
        for (std::size_t k = i; k < i + 320; ++k) sum += double(s[k]) * s[k];
        out.push_back(std::sqrt(sum / 320));
    }
    return out;
}

}  // namespace

TEST_CASE("the watchable report page (--report-media) embeds the speech as Ogg Vorbis and the output in the same bytes each run", "[batch]") {
    test::TempDir dir("reportmedia");
    const fs::path audio = write_speechlike(dir / "a.wav", 150, 4.0);
    fs::create_directories(dir / "one");
    fs::create_directories(dir / "two");
    auto animate = [&](const fs::path& folder, const std::string& output, std::vector<std::string> extra) {
        std::vector<std::string> args{audio.string(), "--rig", test::bundled_rig().string(), "--profile",
                                      test::bundled_profile().string(), "-o", (folder / output).string()};
        args.insert(args.end(), extra.begin(), extra.end());
        return test::run_promanim(args);
    };
    for (const fs::path& folder : {dir / "one", dir / "two"}) {
        const auto r = animate(folder, "a.glb", {"--report", (folder / "a.html").string(), "--report-media"});
        INFO(r.err);
        REQUIRE(r.exit_code == 0);
    }
    const std::string html = test::read_text(dir / "one" / "a.html");
    CHECK(html == test::read_text(dir / "two" / "a.html"));  // deterministic, the Ogg serial number too

    // The model: the output, byte for byte (compressed), with the name of the animation to play.
    CHECK(embedded_model(html) == test::read_text(dir / "one" / "a.glb"));
    CHECK_THAT(html, Catch::Contains("data-animation=\"promanim\""));

    // The audio: Ogg Vorbis that decodes to the speech (same length, same loudness contour).
    const std::string ogg = from_base64(between(html, "<audio id=\"audio\" preload=\"auto\" src=\"data:audio/ogg;base64,", "\""));
    REQUIRE(ogg.size() > 1000);
    CHECK(ogg.compare(0, 4, "OggS") == 0);
    CHECK(ogg.find("\x01vorbis") != std::string::npos);
    CHECK(ogg.size() < std::size_t{4 * 32000 / 8});  // a small bitrate: under 32 kbit/s over 4 s
    {
        std::ofstream(dir / "embedded.ogg", std::ios::binary) << ogg;
    }
    const Audio original = decode_audio(audio, DecodeParams{});
    const Audio embedded = decode_audio(dir / "embedded.ogg", DecodeParams{});  // libogg checks every page's CRC
    CHECK(embedded.source.format.find("OGG") != std::string::npos);
    CHECK(std::fabs(embedded.duration_s() - original.duration_s()) < 0.01);
    const std::vector<double> a = frame_rms(original.samples), b = frame_rms(embedded.samples);
    REQUIRE(a.size() > 100);
    double ab = 0, aa = 0, bb = 0;
    for (std::size_t i = 0; i < std::min(a.size(), b.size()); ++i) {
        ab += a[i] * b[i];
        aa += a[i] * a[i];
        bb += b[i] * b[i];
    }
    CHECK(ab / std::sqrt(aa * bb) > 0.98);
    CHECK(std::sqrt(bb / aa) == Approx(1.0).margin(0.2));

    // The 3D panel's three.js when this build carries it, else the page says the panel is unavailable.
    if (report_threejs_version().empty()) {
        CHECK(html.find("id=\"three-modules\"") == std::string::npos);
        CHECK_THAT(html, Catch::Contains("3D panel unavailable: this promanim was built without three.js"));
    } else {
        const auto modules = nlohmann::json::parse(between(html, "<script type=\"application/json\" id=\"three-modules\">", "</script>"));
        CHECK(modules["version"] == report_threejs_version());
        std::set<std::string> names;
        for (const auto& m : modules["modules"]) {
            names.insert(m["name"].get<std::string>());
            CHECK(from_base64(m["gzip"].get<std::string>()).compare(0, 2, "\x1f\x8b") == 0);  // gzip
        }
        CHECK(names == std::set<std::string>{"three.core.js", "three.module.js", "BufferGeometryUtils.js",
                                              "SkeletonUtils.js", "GLTFLoader.js", "OrbitControls.js"});
    }
    // Offline: the only URIs are data: URIs; nothing names a host.
    CHECK(count(html, "src=") == count(html, "src=\"data:"));
    CHECK(html.find("https://") == std::string::npos);
    CHECK(html.find("href=") == std::string::npos);

    // A .gltf output: its side-car buffer is inlined, so the page still holds the whole model.
    {
        const auto r = animate(dir / "one", "c.gltf", {"--report", (dir / "one" / "c.html").string(), "--report-media"});
        INFO(r.err);
        REQUIRE(r.exit_code == 0);
        const auto doc = nlohmann::json::parse(embedded_model(test::read_text(dir / "one" / "c.html")));
        REQUIRE(doc["buffers"].size() == 1);
        const std::string uri = doc["buffers"][0]["uri"].get<std::string>();
        const std::string prefix = "data:application/octet-stream;base64,";
        REQUIRE(uri.compare(0, prefix.size(), prefix) == 0);
        CHECK(from_base64(uri.substr(prefix.size())) == test::read_text(dir / "one" / "c.bin"));
    }

    // Opt-in: without --report there is nothing to make watchable (usage error, no output); the
    // batch's pages stay lane-only unless asked, and --report-media there needs pages.
    const auto alone = animate(dir.path(), "d.glb", {"--report-media"});
    CHECK(alone.exit_code == 2);
    CHECK_THAT(alone.err, Catch::Contains("--report-media") && Catch::Contains("--report"));
    CHECK(!fs::exists(dir / "d.glb"));
    auto batch = batch_args({audio}, dir / "batch");
    auto unasked = batch;
    unasked.push_back("--report-media");
    CHECK(test::run_promanim(unasked).exit_code == 2);
    auto lanes = batch;
    lanes.push_back("--reports");
    REQUIRE(test::run_promanim(lanes).exit_code == 0);
    CHECK(test::read_text(dir / "batch" / "a.report.html").find("<audio") == std::string::npos);
    auto watch = lanes;
    watch.push_back("--report-media");
    REQUIRE(test::run_promanim(watch).exit_code == 0);  // the side-car records the change: not up to date
    CHECK(embedded_model(test::read_text(dir / "batch" / "a.report.html")) ==
          test::read_text(dir / "batch" / "a.glb"));
}

TEST_CASE("run_ranges covers every item once in contiguous ranges, run_tasks runs every task", "[batch][threads]") {
    for (unsigned threads : {1u, 2u, 3u, 7u}) {
        for (std::size_t n : {std::size_t{0}, std::size_t{1}, std::size_t{5}, std::size_t{1000}}) {
            INFO(threads << " threads, " << n << " items");
            std::vector<int> hits(n, 0);
            std::vector<std::pair<std::size_t, std::size_t>> ranges;
            std::mutex m;
            run_ranges(threads, n, 100, [&](std::size_t begin, std::size_t end) {
                for (std::size_t i = begin; i < end; ++i) ++hits[i];
                const std::lock_guard<std::mutex> lock(m);
                ranges.emplace_back(begin, end);
            });
            CHECK(std::count(hits.begin(), hits.end(), 1) == static_cast<std::ptrdiff_t>(n));
            // At most one range per thread, and none shorter than the minimum unless there is only one.
            CHECK(ranges.size() <= threads);
            if (n > 0) CHECK(ranges.size() == std::min<std::size_t>(threads, std::max<std::size_t>(1, n / 100)));
            for (const auto& [begin, end] : ranges)
                if (ranges.size() > 1) CHECK(end - begin >= 100);
        }
    }
    std::atomic<int> ran{0};
    std::vector<std::function<void()>> tasks;
    for (int i = 0; i < 9; ++i) tasks.emplace_back([&ran] { ++ran; });
    run_tasks(2, tasks);
    CHECK(ran == 9);
}

TEST_CASE("run_tasks finishes every task and then rethrows the first failure in task order", "[batch][threads]") {
    std::atomic<int> ran{0};
    std::vector<std::function<void()>> tasks = {
        [&] { ++ran; },
        [&] { ++ran; throw std::runtime_error("task 1"); },
        [&] { ++ran; throw std::runtime_error("task 2"); },
        [&] { ++ran; },
    };
    for (unsigned threads : {1u, 2u, 4u}) {
        ran = 0;
        INFO(threads << " threads");
        try {
            run_tasks(threads, tasks);
            FAIL("no exception");
        } catch (const std::runtime_error& e) {
            CHECK(std::string(e.what()) == "task 1");
        }
        CHECK(ran == 4);
    }
    CHECK(resolve_threads(3) == 3);
    CHECK(resolve_threads(0) == available_cpus());
    CHECK(available_cpus() >= 1);
}
