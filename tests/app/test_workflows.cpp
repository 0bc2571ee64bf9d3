// The users' workflows on top of gpusim run: sweeps (spec expansion, local
// mode, resuming, failures), regressions against goldens, and the timeline.

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <set>
#include <sstream>

#include <sys/wait.h>
#include <unistd.h>

#include "app/frames.hpp"
#include "app/report.hpp"
#include "app/simulation.hpp"
#include "app/sweep.hpp"
#include "common/error.hpp"
#include "gpu/common/timeline_windows.hpp"
#include "support/paths.hpp"
#include "support/synthetic.hpp"
#include "trace/parser.hpp"

namespace gpusim::test {
namespace {

namespace fs = std::filesystem;

std::string slurp(const fs::path& p) {
    std::ifstream f(p, std::ios::binary);
    std::stringstream ss;
    ss << f.rdbuf();
    return ss.str();
}

fs::path scratch(const std::string& name) {
    const fs::path d = fs::path(::testing::TempDir()) / "gpusim_workflows" / name;
    fs::remove_all(d);
    fs::create_directories(d);
    return d;
}

void write(const fs::path& p, const std::string& text) {
    std::ofstream(p) << text;
}

std::string trace(const std::string& name) {
    return (source_dir() / "traces/glmark2" / (name + ".trace")).string();
}

// Runs a gpusim command; returns its exit status and output.
std::pair<int, std::string> gpusim(const std::string& args, const fs::path& log,
                                   const std::string& env = "") {
    const std::string cmd = (env.empty() ? "" : "env " + env + " ") + std::string(GPUSIM_BINARY) +
                            " " + args + " > " + log.string() + " 2>&1";
    const int rc = std::system(cmd.c_str());
    return {WIFEXITED(rc) ? WEXITSTATUS(rc) : -1, slurp(log)};
}

std::vector<std::map<std::string, std::string>> read_csv(const fs::path& p) {
    std::ifstream in(p);
    std::string line;
    std::vector<std::string> head;
    std::vector<std::map<std::string, std::string>> rows;
    auto split = [](const std::string& s) {
        std::vector<std::string> out;
        std::string cur;
        bool q = false;
        for (size_t i = 0; i < s.size(); ++i) {
            const char c = s[i];
            if (q && c == '"' && i + 1 < s.size() && s[i + 1] == '"') {
                cur += '"';
                ++i;
            } else if (c == '"') {
                q = !q;
            } else if (c == ',' && !q) {
                out.push_back(cur);
                cur.clear();
            } else {
                cur += c;
            }
        }
        out.push_back(cur);
        return out;
    };
    std::getline(in, line);
    head = split(line);
    while (std::getline(in, line)) {
        const auto cells = split(line);
        std::map<std::string, std::string> r;
        for (size_t i = 0; i < head.size() && i < cells.size(); ++i) r[head[i]] = cells[i];
        rows.push_back(r);
    }
    return rows;
}

TEST(Sweep, ExpandsTheGridForEveryTraceWithDistinctKeys) {
    const fs::path d = scratch("expand");
    write(d / "spec.yaml",
          "traces: [" + trace("shading-shading_phong") + ", " + trace("terrain") +
              "]\ngrid:\n  gpu.cores: [2, 4, 8]\n  dram.preset: [lpddr4-3200, gddr6-14000]\n"
              "set: [l2.size_kb=256]\nfidelity: detailed\nframes: 0-1\n");
    const auto spec = app::sweep::load_spec((d / "spec.yaml").string());
    const auto jobs = app::sweep::expand(spec, (d / "out").string(), "v1");
    ASSERT_EQ(jobs.size(), 2u * 3u * 2u);
    std::set<std::string> keys;
    for (const auto& j : jobs) keys.insert(j.key);
    EXPECT_EQ(keys.size(), jobs.size());
    // Odometer order, the last key fastest, trace-major.
    EXPECT_EQ(jobs[0].point, (std::vector<std::pair<std::string, std::string>>{
                                 {"gpu.cores", "2"}, {"dram.preset", "lpddr4-3200"}}));
    EXPECT_EQ(jobs[1].point[1].second, "gddr6-14000");
    EXPECT_EQ(jobs[2].point[0].second, "4");
    EXPECT_NE(jobs[6].trace, jobs[0].trace);
    const std::vector<std::string> want = {"--set",      "l2.size_kb=256",
                                           "--set",      "gpu.cores=2",
                                           "--set",      "dram.preset=lpddr4-3200",
                                           "--fidelity", "detailed",
                                           "--frames",   "0-1"};
    EXPECT_EQ(jobs[0].args, want);
    // The key covers the simulator's version and the resolved config.
    const auto again = app::sweep::expand(spec, (d / "out").string(), "v1");
    const auto other = app::sweep::expand(spec, (d / "out").string(), "v2");
    EXPECT_EQ(again[3].key, jobs[3].key);
    EXPECT_NE(other[3].key, jobs[3].key);
}

TEST(Sweep, BadSpecsNameTheFileLineAndKey) {
    const fs::path d = scratch("bad");
    write(d / "a.yaml",
          "traces: [" + trace("terrain") + "]\ngrid:\n  gpu.cores: [2]\nfidleity: detailed\n");
    try {
        app::sweep::load_spec((d / "a.yaml").string());
        FAIL() << "an unknown key must be an error";
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("a.yaml line 4: unknown key 'fidleity'"),
                  std::string::npos)
            << e.what();
    }
    write(d / "b.yaml", "traces: [" + trace("terrain") + "]\ngrid:\n  gpu.cores: [2, 0]\n");
    try {
        app::sweep::expand(app::sweep::load_spec((d / "b.yaml").string()), (d / "out").string(),
                           "v");
        FAIL() << "a grid value out of range must fail before anything runs";
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("gpu.cores"), std::string::npos) << e.what();
        EXPECT_NE(std::string(e.what()).find("b.yaml"), std::string::npos) << e.what();
    }
    write(d / "d.yaml", "traces: [" + trace("terrain") + "]\nfidelity: [detailed, approximate]\n");
    try {
        app::sweep::load_spec((d / "d.yaml").string());
        FAIL() << "a list where a name belongs must be an error";
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("d.yaml line 2"), std::string::npos) << e.what();
    }
    write(d / "c.yaml", "traces: [/no/such.trace]\n");
    EXPECT_THROW(app::sweep::expand(app::sweep::load_spec((d / "c.yaml").string()),
                                    (d / "out").string(), "v"),
                 Error);
}

TEST(Sweep, LocalModeRecordsFailuresResumesAndTabulates) {
    const fs::path d = scratch("local");
    // A truncated copy of a trace: its jobs fail, the others go on.
    const std::string good = trace("shading-shading_phong");
    std::string bytes = slurp(good);
    write(d / "truncated.trace", bytes.substr(0, bytes.size() / 3));
    write(d / "spec.yaml", "traces: [" + good + ", " + (d / "truncated.trace").string() +
                               "]\ngrid:\n  gpu.cores: [2, 4]\n  raster.quads_per_clock: [2, "
                               "4]\nfidelity: approximate\nframes: 0-1\n");
    const std::string args =
        "sweep " + (d / "spec.yaml").string() + " -o " + (d / "out").string() + " -j 2 -q";
    const auto [rc, out] = gpusim(args, d / "log1.txt");
    EXPECT_EQ(rc, 2) << "failed jobs make the sweep's status non-zero\n" << out;
    EXPECT_NE(out.find("8 jobs: 4 ok, 4 failed"), std::string::npos) << out;
    const auto rows = read_csv(d / "out" / "results.csv");
    ASSERT_EQ(rows.size(), 8u);
    for (const auto& r : rows) {
        if (r.at("trace") == "truncated") {
            EXPECT_EQ(r.at("status"), "failed");
            EXPECT_NE(r.at("error").find("truncated.trace"), std::string::npos)
                << "the error names the file: " << r.at("error");
        } else {
            EXPECT_EQ(r.at("status"), "ok");
            EXPECT_GT(std::stod(r.at("cycles_per_frame")), 0.0);
            EXPECT_GT(std::stod(r.at("frame_time_us")), 0.0);
            EXPECT_FALSE(r.at("bottleneck").empty());
            EXPECT_GT(std::stod(r.at("util.shader")), 0.0);
            EXPECT_GT(std::stod(r.at("bytes.l2.vertex")), 0.0);
            EXPECT_GT(std::stod(r.at("dram_peak_gbps")), 0.0);
            EXPECT_TRUE(r.count("hit.l2"));
        }
    }
    // Twice the cores: fewer cycles on the shader-bound phong scene.
    std::map<std::string, double> cyc;
    for (const auto& r : rows)
        if (r.at("status") == "ok" && r.at("raster.quads_per_clock") == "4")
            cyc[r.at("gpu.cores")] = std::stod(r.at("cycles_per_frame"));
    EXPECT_LT(cyc["4"], cyc["2"]);
    // Again: the four good jobs are skipped, the failed ones retried.
    const fs::path ok_job = [&] {
        for (const auto& e : fs::directory_iterator(d / "out" / "jobs"))
            if (e.path().filename().string().rfind("shading", 0) == 0) return e.path();
        return fs::path();
    }();
    const auto before = fs::last_write_time(ok_job / "report.json");
    const auto [rc2, out2] =
        gpusim("sweep " + (d / "spec.yaml").string() + " -o " + (d / "out").string() + " -j 2",
               d / "log2.txt");
    EXPECT_EQ(rc2, 2);
    EXPECT_NE(out2.find("8 jobs, 4 already done, 4 to run"), std::string::npos) << out2;
    EXPECT_EQ(fs::last_write_time(ok_job / "report.json"), before)
        << "a finished job is not run again";
    EXPECT_EQ(read_csv(d / "out" / "results.csv"), rows) << "the same table";
}

// The regression workflow end to end on a manifest of its own: goldens
// written, an unchanged model passes, and a deliberately changed timing
// parameter is caught and named.
TEST(Regress, CatchesADeliberatelyChangedTimingParameter) {
    const fs::path d = scratch("regress");
    write(d / "m.yaml", "root: " + source_dir().string() +
                            "\ngolden: m.golden.json\ntolerance: {cycles: 0.001, dram_bytes: "
                            "0.001, busy: 0.001}\nruns:\n"
                            "  - trace: traces/glmark2/shading-shading_phong.trace\n    reference: "
                            "traces/glmark2/shading-shading_phong\n"
                            "    fidelity: approximate\n"
                            "  - trace: traces/glmark2/texture-texture-filter_linear.trace\n    "
                            "name: filter\n    fidelity: detailed\n"
                            "    config: tiny\n");
    const std::string m = (d / "m.yaml").string() + " -o " + (d / "runs").string() + " -q";
    auto [rc0, out0] = gpusim("regress " + m, d / "log0.txt");
    EXPECT_NE(rc0, 0) << "no goldens yet";
    EXPECT_NE(out0.find("--update"), std::string::npos) << out0;
    auto [rc1, out1] = gpusim("regress --update " + m, d / "log1.txt");
    ASSERT_EQ(rc1, 0) << out1;
    const auto golden = nlohmann::json::parse(slurp(d / "m.golden.json"));
    ASSERT_TRUE(golden["runs"].contains("filter"));
    const auto& phong = golden["runs"]["shading-shading_phong@approximate"];
    EXPECT_EQ(phong["frames"].size(), 3u);
    EXPECT_EQ(phong["frames"][1]["mesa"], "match") << "the Mesa envelope verdict is recorded";
    EXPECT_EQ(phong["frames"][1]["image"].get<std::string>().size(), 16u);
    EXPECT_GT(phong["busy"]["shader"].get<uint64_t>(), 0u);
    auto [rc2, out2] = gpusim("regress " + m, d / "log2.txt");
    EXPECT_EQ(rc2, 0) << out2;
    EXPECT_NE(out2.find("2 runs, 0 regressions"), std::string::npos) << out2;
    auto [rc3, out3] = gpusim("regress --set l2.latency=60 " + m, d / "log3.txt");
    EXPECT_EQ(rc3, 1) << out3;
    EXPECT_NE(out3.find("REGRESSION"), std::string::npos) << out3;
    EXPECT_NE(out3.find("cycles"), std::string::npos) << out3;
    EXPECT_NE(out3.find("filter"), std::string::npos) << out3;
    EXPECT_EQ(out3.find("image"), std::string::npos)
        << "timing parameters never change the pixels\n"
        << out3;
    // --update takes the change in, and says what changed.
    auto [rc4, out4] = gpusim("regress --update --set l2.latency=60 " + m, d / "log4.txt");
    EXPECT_EQ(rc4, 0);
    EXPECT_NE(out4.find("cycles"), std::string::npos) << out4;
    auto [rc5, out5] = gpusim("regress --set l2.latency=60 " + m, d / "log5.txt");
    EXPECT_EQ(rc5, 0) << out5;
}

TEST(Regress, BadManifestsNameTheFileAndLine) {
    const fs::path d = scratch("regress_bad");
    write(d / "m.yaml", "runs:\n  - trace: x.trace\n    fidelty: detailed\n");
    auto [rc, out] = gpusim("regress " + (d / "m.yaml").string() + " -o " + (d / "runs").string(),
                            d / "log.txt");
    EXPECT_EQ(rc, 1);
    EXPECT_NE(out.find("m.yaml line 3: unknown run key 'fidelty'"), std::string::npos) << out;
    write(d / "n.yaml", "runs:\n  - trace: [a, b]\n");
    auto [rc2, out2] = gpusim("regress " + (d / "n.yaml").string() + " -o " + (d / "runs").string(),
                              d / "log2.txt");
    EXPECT_EQ(rc2, 1);
    EXPECT_NE(out2.find("n.yaml line 2"), std::string::npos) << out2;
    auto [rc3, out3] =
        gpusim("regress " + (d / "missing.yaml").string() + " -o " + (d / "runs").string(),
               d / "log3.txt");
    EXPECT_EQ(rc3, 1);
    EXPECT_NE(out3.find("missing.yaml: cannot read the regression manifest"), std::string::npos)
        << out3;
}

// Per track, the busy cycles of the spans; per name, the counter events.
struct TimelineSums {
    std::map<std::pair<int, std::string>, uint64_t> busy;
    std::map<std::string, size_t> counters;
    std::map<std::string, size_t> warps_begun, warps_ended;  // per core track
    size_t draw_spans = 0, frame_markers = 0, frame_spans = 0;
};
TimelineSums sum_timeline(const nlohmann::json& t) {
    TimelineSums out;
    std::map<std::pair<int, int>, std::string> names;
    for (const auto& e : t.at("traceEvents"))
        if (e.at("ph") == "M" && e.at("name") == "thread_name")
            names[{e.at("pid"), e.at("tid")}] = e.at("args").at("name");
    for (const auto& e : t.at("traceEvents")) {
        const std::string ph = e.at("ph");
        if (ph == "X" && e.at("tid") == 0) {
            ++out.draw_spans;
        } else if (ph == "X") {
            EXPECT_GE(e.at("dur").get<double>(), 0.0);
            const int pid = e.at("pid");
            out.busy[{pid, names.at({pid, e.at("tid")})}] +=
                e.at("args").at("busy_cycles").get<uint64_t>();
            if (e.at("name").get<std::string>().rfind("frame ", 0) == 0) ++out.frame_spans;
        } else if (ph == "C") {
            ++out.counters[e.at("name")];
        } else if (ph == "i") {
            ++out.frame_markers;
        } else if (ph == "b") {
            ++out.warps_begun[names.at({e.at("pid"), e.at("tid")})];
        } else if (ph == "e") {
            ++out.warps_ended[names.at({e.at("pid"), e.at("tid")})];
        }
    }
    return out;
}

// Issue 9: "A test checks that the JSON is valid and that the spans on each
// track add up to that block's busy cycles in the report."
TEST(Timeline, IsValidJsonWhoseSpansAddUpToEachBlocksBusyCycles) {
    const fs::path d = scratch("timeline");
    const std::string t = trace("texture-texture-filter_linear");
    auto [rc, out] = gpusim("run " + t + " -o " + (d / "a").string() +
                                " -q --fidelity detailed --timeline " + (d / "t.json").string(),
                            d / "log.txt");
    ASSERT_EQ(rc, 0) << out;
    const auto tl = nlohmann::json::parse(slurp(d / "t.json"));  // throws on invalid JSON
    const auto rep = nlohmann::json::parse(slurp(d / "a" / "report.json"));
    const auto& units = rep.at("timing").at("units");
    const TimelineSums s = sum_timeline(tl);
    size_t checked = 0;
    for (const auto& [name, u] : units.items()) {
        const uint64_t busy = u.at("busy");
        for (int pid : {1, 2}) {  // per draw, per window
            const auto it = s.busy.find({pid, name});
            EXPECT_EQ(it == s.busy.end() ? 0 : it->second, busy)
                << name << (pid == 1 ? " per draw" : " per window");
            ++checked;
        }
    }
    EXPECT_GT(checked, 30u);
    // Per batch: every block that charges work in pieces adds up too, and
    // each core shows every warp it ran.
    EXPECT_FALSE(tl.at("otherData").at("batch_spans_truncated").get<bool>());
    for (const char* b : {"vertex_fetch", "clip", "raster", "rop", "core0_tex", "cp", "copy"}) {
        const auto it = s.busy.find({4, b});
        ASSERT_NE(it, s.busy.end()) << b << " has batch spans";
        EXPECT_EQ(it->second, units.at(b).at("busy").get<uint64_t>()) << b << " per batch";
    }
    const auto& stats = rep.at("timing").at("statistics");
    for (const std::string core : {"core0", "core1", "core2", "core3"}) {
        const uint64_t warps = stats.value(core + ".vertex_warps", uint64_t(0)) +
                               stats.value(core + ".fragment_warps", uint64_t(0));
        EXPECT_GT(warps, 0u);
        EXPECT_EQ(s.warps_begun.at(core), warps) << core;
        EXPECT_EQ(s.warps_ended.at(core), warps) << core;
    }
    EXPECT_GT(units.at("core0").at("busy").get<uint64_t>(), 0u);
    EXPECT_GT(units.at("dram.ch0").at("busy").get<uint64_t>(), 0u);
    size_t draws = 0;
    for (const auto& f : rep.at("frames")) draws += f.at("draws").size();
    EXPECT_EQ(s.draw_spans, draws) << "a marker span per draw";
    EXPECT_EQ(s.frame_markers, rep.at("frames").size()) << "a marker per presented frame";
    for (const char* c : {"queue occupancy", "DRAM GB/s", "warps resident", "DRAM queue (bursts)"})
        EXPECT_GT(s.counters.count(c), 0u) << c;
    // The timeline observes; it changes nothing in the report.
    auto [rc2, out2] = gpusim("run " + t + " -o " + (d / "b").string() + " -q --fidelity detailed",
                              d / "log2.txt");
    ASSERT_EQ(rc2, 0);
    EXPECT_EQ(slurp(d / "a" / "report.json"), slurp(d / "b" / "report.json"));
}

TEST(ShaderCache, ASecondRunReadsEveryShaderBackAndChangesNothing) {
    // The on-disk shader cache (model/shader/program_cache.hpp): the first
    // run compiles and writes an entry per compiled shader and linked
    // program, the second finds them all, and the frames and report are
    // those of a run without the cache, byte for byte.
    const fs::path d = scratch("shader_cache");
    const std::string t = trace("texture-texture-filter_linear");
    auto run = [&](const std::string& cache, const std::string& out) {
        return gpusim("run " + t + " -o " + (d / out).string() + " -q --fidelity detailed",
                      d / (out + ".log"), "GPUSIM_SHADER_CACHE=" + cache);
    };
    const std::string dir = (d / "cache").string();
    const std::vector<std::pair<std::string, std::string>> runs = {
        {"off", "none"}, {dir, "first"}, {dir, "second"}};
    for (const auto& [cache, out] : runs) {
        auto [rc, log] = run(cache, out);
        ASSERT_EQ(rc, 0) << log;
    }
    const auto host = [&](const std::string& out) {
        return nlohmann::json::parse(slurp(d / out / "host.json"));
    };
    EXPECT_FALSE(host("none").contains("shader_cache"));
    const auto first = host("first").at("shader_cache"), second = host("second").at("shader_cache");
    EXPECT_EQ(first.at("dir"), dir);
    EXPECT_EQ(first.at("hits"), 0);
    EXPECT_GT(first.at("writes").get<int>(), 2) << "two shaders and their program at least";
    EXPECT_EQ(first.at("misses"), first.at("writes"));
    EXPECT_EQ(second.at("hits"), first.at("writes"));
    EXPECT_EQ(second.at("misses"), 0);
    EXPECT_EQ(second.at("writes"), 0);
    size_t entries = 0;
    for (const auto& e : fs::directory_iterator(dir)) entries += e.path().extension() == ".bin";
    EXPECT_EQ(entries, first.at("writes").get<size_t>());
    for (const char* out : {"first", "second"}) {
        EXPECT_EQ(slurp(d / out / "report.json"), slurp(d / "none" / "report.json")) << out;
        size_t frames = 0;
        for (const auto& f : fs::directory_iterator(d / "none" / "frames")) {
            EXPECT_EQ(slurp(d / out / "frames" / f.path().filename()), slurp(f.path()))
                << out << " " << f.path();
            ++frames;
        }
        EXPECT_GT(frames, 0u);
    }
}

// host.json's simulated_core_cycles is the report's timing.core_cycles (the
// run's simulated cycles), quiet or not: a quiet run does not build the
// summary's report again and reads them from the timing model. With frame
// sampling, the frames not simulated do not count (they are estimated).
TEST(Run, HostJsonCountsTheReportsSimulatedCycles) {
    const fs::path d = scratch("host_cycles");
    const std::string t = trace("texture-texture-filter_linear");
    for (const std::string args : {"--fidelity approximate", "--fidelity detailed -q",
                                   "--sampling frames --frames none -q"}) {
        auto [rc, log] = gpusim("run " + t + " -o " + (d / "o").string() + " " + args, d / "o.log");
        ASSERT_EQ(rc, 0) << log;
        const auto host = nlohmann::json::parse(slurp(d / "o" / "host.json"));
        const auto report = nlohmann::json::parse(slurp(d / "o" / "report.json"));
        const uint64_t cycles = report.at("timing").at("core_cycles").get<uint64_t>();
        EXPECT_GT(cycles, 0u) << args;
        EXPECT_EQ(host.at("simulated_core_cycles").get<uint64_t>(), cycles) << args;
        // The summary's total line, when not quiet.
        EXPECT_EQ(log.find("total") != std::string::npos, args.find("-q") == std::string::npos)
            << args << "\n"
            << log;
    }
}

TEST(Timeline, StaysBoundedAndStillAddsUp) {
    const fs::path d = scratch("timeline_bounded");
    const std::string t = trace("terrain");
    auto [rc, out] = gpusim("run " + t + " -o " + (d / "a").string() +
                                " -q --frames 0-1 --timeline " + (d / "t.json").string() +
                                " --timeline-interval 100 --timeline-max-windows 16 "
                                "--timeline-max-draws 4 --timeline-max-batches 50",
                            d / "log.txt");
    ASSERT_EQ(rc, 0) << out;
    const auto tl = nlohmann::json::parse(slurp(d / "t.json"));
    const auto rep = nlohmann::json::parse(slurp(d / "a" / "report.json"));
    EXPECT_LE(tl.at("otherData").at("windows").get<size_t>(), 16u);
    EXPECT_GT(tl.at("otherData").at("interval_core_cycles").get<uint64_t>(), 100u)
        << "the windows widened as they merged";
    const TimelineSums s = sum_timeline(tl);
    EXPECT_EQ(s.draw_spans, 0u) << "more draws than --timeline-max-draws: spans per frame instead";
    EXPECT_GT(s.frame_spans, 0u);
    for (const auto& [name, u] : rep.at("timing").at("units").items())
        for (int pid : {1, 2}) {
            const auto it = s.busy.find({pid, name});
            EXPECT_EQ(it == s.busy.end() ? 0 : it->second, u.at("busy").get<uint64_t>())
                << name << " pid " << pid;
        }
    EXPECT_EQ(tl.at("otherData").at("batch_spans").get<size_t>(), 50u);
    EXPECT_TRUE(tl.at("otherData").at("batch_spans_truncated").get<bool>())
        << "the batch spans stop at their bound, and say so";
    EXPECT_LT(fs::file_size(d / "t.json"), 200u * 1024u);
}

TEST(Timeline, RefusesSampledAndFunctionalRuns) {
    const fs::path d = scratch("timeline_bad");
    const std::string t = trace("shading-shading_phong") + " -o " + (d / "a").string() +
                          " -q --timeline " + (d / "t.json").string();
    auto [rc1, out1] = gpusim("run " + t + " --fidelity functional", d / "log1.txt");
    EXPECT_EQ(rc1, 1);
    EXPECT_NE(out1.find("--timeline needs a timing fidelity"), std::string::npos) << out1;
    auto [rc2, out2] = gpusim("run " + t + " --sampling frames", d / "log2.txt");
    EXPECT_EQ(rc2, 1);
    EXPECT_NE(out2.find("--timeline needs a run without --sampling"), std::string::npos) << out2;
}

TEST(TimelineWindows, MergingKeepsEveryCounterSumAndDoublesTheWidth) {
    gpu::TimelineWindows w(10, 4, {5, 0}, 0);
    uint64_t a = 5, b = 0;
    for (uint64_t i = 1; i <= 11; ++i) {
        a += i;
        b += 2 * i;
        w.close(i * 10, {a, b}, {double(i)});
    }
    ASSERT_LE(w.windows().size(), 4u);
    EXPECT_GT(w.interval(), 10u);
    uint64_t sa = 0, sb = 0;
    uint64_t end = 0;
    for (const auto& x : w.windows()) {
        EXPECT_EQ(x.start, end) << "windows tile the run";
        end = x.end;
        sa += x.delta[0];
        sb += x.delta[1];
    }
    EXPECT_EQ(end, 110u);
    EXPECT_EQ(sa, a - 5);
    EXPECT_EQ(sb, b);
    double mean = 0;
    uint32_t n = 0;
    for (const auto& x : w.windows()) {
        mean += x.gauge[0] * x.samples;
        n += x.samples;
    }
    EXPECT_EQ(n, 11u);
    EXPECT_DOUBLE_EQ(mean / n, 6.0) << "gauges merge as sample-weighted means";
}

}  // namespace
}  // namespace gpusim::test

namespace gpusim::test {
namespace {

// A trace that clears an RGBA8 framebuffer object to red, draws a green
// quad into it, reads it back, then clears the window to blue and presents.
// Returns the call numbers of the FBO's clear, the draw, the glReadPixels,
// the window's clear and the swap.
std::vector<uint64_t> write_snapshot_scene(const std::string& path) {
    SyntheticTrace t(path, 32, 32);
    t.call("glGetError", {}, Calls::u(0));  // before anything: a snapshot here has no framebuffer
    t.program(
        "precision mediump float;\nvarying vec2 uv;\nuniform float g;\n"
        "void main() { gl_FragColor = vec4(0.0, g, 0.0, 1.0); }\n");
    t.quad();
    t.uniform("g", 1.0f);
    t.call("glGenTextures", {Calls::i(1), Calls::arr(Calls::u(9))});
    t.call("glBindTexture", {Calls::u(GL_TEXTURE_2D), Calls::u(9)});
    t.call("glTexImage2D",
           {Calls::u(GL_TEXTURE_2D), Calls::i(0), Calls::u(GL_RGBA), Calls::i(16), Calls::i(16),
            Calls::i(0), Calls::u(GL_RGBA), Calls::u(GL_UNSIGNED_BYTE), Calls::null()});
    t.call("glGenFramebuffers", {Calls::i(1), Calls::arr(Calls::u(4))});
    t.call("glBindFramebuffer", {Calls::u(GL_FRAMEBUFFER), Calls::u(4)});
    t.call("glFramebufferTexture2D", {Calls::u(GL_FRAMEBUFFER), Calls::u(GL_COLOR_ATTACHMENT0),
                                      Calls::u(GL_TEXTURE_2D), Calls::u(9), Calls::i(0)});
    t.call("glViewport", {Calls::i(0), Calls::i(0), Calls::i(16), Calls::i(16)});
    t.call("glClearColor", {Calls::f(1), Calls::f(0), Calls::f(0), Calls::f(1)});
    t.call("glClear", {Calls::u(GL_COLOR_BUFFER_BIT)});
    t.draw();
    t.call("glReadPixels", {Calls::i(0), Calls::i(0), Calls::i(16), Calls::i(16), Calls::u(GL_RGBA),
                            Calls::u(GL_UNSIGNED_BYTE), Calls::ptr(0x1234)});
    t.call("glBindFramebuffer", {Calls::u(GL_FRAMEBUFFER), Calls::u(0)});
    t.call("glViewport", {Calls::i(0), Calls::i(0), Calls::i(32), Calls::i(32)});
    t.call("glClearColor", {Calls::f(0), Calls::f(0), Calls::f(1), Calls::f(1)});
    t.call("glClear", {Calls::u(GL_COLOR_BUFFER_BIT)});
    t.swap();
    t.close();
    std::vector<uint64_t> calls;
    trace::Parser p(path);
    trace::Call c;
    uint64_t first_clear = 0;
    while (p.next(c)) {
        const std::string n = c.name();
        if (n == "glClear" && !first_clear)
            first_clear = c.no, calls.push_back(c.no);
        else if (n == "glDrawArrays" || n == "glReadPixels" || n == "eglSwapBuffers" ||
                 (n == "glClear" && c.no != first_clear))
            calls.push_back(c.no);
    }
    return calls;
}

// The one colour of an image, or {-1} when it has several.
std::vector<int> only_colour(const func::Image& img) {
    for (size_t i = 3; i < img.rgb.size(); ++i)
        if (img.rgb[i] != img.rgb[i % 3]) return {-1};
    return {img.rgb[0], img.rgb[1], img.rgb[2]};
}

// Issue 17: "gpusim run TRACE --snapshot CALLSET -o DIR writes
// DIR/snapshots/NNNNNNNNNN.png for each call in the set ... what glretrace's
// snapshot at that call shows: the framebuffer bound for drawing after the
// call (its first draw buffer), and for a present, the frame presented ... It
// works at every fidelity and does not change report.json."
TEST(Snapshot, WritesWhatEachCallLeftInTheDrawFramebufferAndChangesNoFigure) {
    const fs::path d = scratch("snapshot");
    const std::string tr = (d / "scene.trace").string();
    const std::vector<uint64_t> c = write_snapshot_scene(tr);
    ASSERT_EQ(c.size(), 5u);  // FBO clear, draw, read, window clear, swap
    const std::string set = fmt::format("0,{},readpixels,frame", c[0]);
    for (const std::string fidelity : {"functional", "approximate", "detailed"}) {
        const fs::path plain = d / ("plain_" + fidelity), snap = d / ("snap_" + fidelity);
        ASSERT_EQ(gpusim("run " + tr + " -q --fidelity " + fidelity + " -o " + plain.string(),
                         d / "log.txt")
                      .first,
                  0);
        const auto [rc, out] = gpusim("run " + tr + " -q --fidelity " + fidelity + " -o " +
                                          snap.string() + " --snapshot " + set,
                                      d / "log.txt");
        ASSERT_EQ(rc, 0) << out;
        EXPECT_EQ(slurp(plain / "report.json"), slurp(snap / "report.json")) << fidelity;
        EXPECT_NE(out.find("warning: call 0: no framebuffer to snapshot"), std::string::npos)
            << out;
        const fs::path s = snap / "snapshots";
        EXPECT_FALSE(fs::exists(s / "0000000000.png"));
        const auto img = [&](uint64_t call) {
            return func::read_png((s / app::snapshot_name(call)).string());
        };
        EXPECT_EQ(only_colour(img(c[0])), (std::vector<int>{255, 0, 0})) << "the FBO, cleared red";
        EXPECT_EQ(img(c[0]).width, 16u);
        EXPECT_EQ(only_colour(img(c[2])), (std::vector<int>{0, 255, 0})) << "the quad drawn in it";
        EXPECT_FALSE(fs::exists(s / app::snapshot_name(c[1]))) << "not asked for";
        EXPECT_EQ(slurp(s / app::snapshot_name(c[4])), slurp(snap / "frames/frame_0000.png"))
            << "a present's snapshot is the frame it shows";
        EXPECT_EQ(only_colour(img(c[4])), (std::vector<int>{0, 0, 255}));
    }
    // `draw`: every draw and clear, in either framebuffer.
    const fs::path all = d / "draws";
    ASSERT_EQ(
        gpusim("run " + tr + " -q --fidelity functional -o " + all.string() + " --snapshot draw",
               d / "log.txt")
            .first,
        0);
    std::set<std::string> files;
    for (const auto& e : fs::directory_iterator(all / "snapshots"))
        files.insert(e.path().filename().string());
    EXPECT_EQ(files, (std::set<std::string>{app::snapshot_name(c[0]), app::snapshot_name(c[1]),
                                            app::snapshot_name(c[3])}));
    // compare takes snapshot folders: llvmpipe's, as apitrace writes them, against ours.
    const auto [crc, cout] =
        gpusim("compare " + (all / "snapshots").string() + " " + all.string(), d / "log.txt");
    EXPECT_EQ(crc, 0) << cout;
    EXPECT_NE(
        cout.find(fmt::format("{:>10} {:>10.2f}", c[1], std::numeric_limits<double>::infinity())),
        std::string::npos)
        << cout;
    // --json: each image's figures and its first worst pixel. A reference
    // whose snapshot of the draw is the red of the clear before it: every
    // pixel is off by 255 in red and green, the first at the bottom left.
    const fs::path ref = d / "ref";
    fs::create_directories(ref);
    fs::copy_file(all / "snapshots" / app::snapshot_name(c[0]), ref / app::snapshot_name(c[1]));
    fs::copy_file(all / "snapshots" / app::snapshot_name(c[3]), ref / app::snapshot_name(c[3]));
    const fs::path js = d / "compare.json";
    ASSERT_EQ(gpusim("compare " + ref.string() + " " + all.string() + " --json " + js.string(),
                     d / "log.txt")
                  .first,
              0);
    const auto j = nlohmann::json::parse(slurp(js));
    ASSERT_EQ(j.size(), 2u) << j.dump();
    EXPECT_EQ(j[0]["call"], c[1]);
    EXPECT_EQ(j[0]["max_error"], 255);
    EXPECT_EQ(j[0]["worst"]["ours"], (std::vector<int>{0, 255, 0}));
    EXPECT_EQ(j[0]["worst"]["reference"], (std::vector<int>{255, 0, 0}));
    EXPECT_EQ(j[0]["worst"]["x"], 0);
    EXPECT_EQ(j[0]["worst"]["y"], 15);  // the first row of the PNG, the top in GL terms
    EXPECT_EQ(j[1]["call"], c[3]);
    EXPECT_TRUE(j[1]["psnr"].is_null()) << "identical: infinite PSNR, null in JSON";
    EXPECT_EQ(j[1]["max_error"], 0);
    EXPECT_FALSE(j[1].contains("worst"));

    const auto [brc, bout] =
        gpusim("run " + tr + " -o " + (d / "bad").string() + " --snapshot 12,fram", d / "log.txt");
    EXPECT_NE(brc, 0);
    EXPECT_NE(bout.find("--snapshot 'fram': expected call numbers"), std::string::npos) << bout;
}

}  // namespace
}  // namespace gpusim::test

namespace gpusim::test {

TEST(Report, WrittenFrameByFrameItIsTheReportInMemoryByteForByte) {
    // gpusim run writes report.json while the run goes, each frame's entry
    // once its figures are final, and lets go of the frame's draws (so that
    // a long trace's run does not grow with it). It must be exactly the
    // report built whole by a run that keeps everything: at the functional
    // level, with timing, and with either sampling method, where a frame
    // estimated from a later representative waits for it. Frame entries are
    // written as JSON text laid out as nlohmann's dump(1) would lay out their
    // value; the whole report is nlohmann's dump of them parsed back, so
    // this also holds that text to nlohmann's layout.
    namespace fs = std::filesystem;
    const fs::path dir = fs::path(::testing::TempDir()) / "gpusim_report_stream";
    fs::create_directories(dir);
    const std::string phong =
        (test::source_dir() / "traces/glmark2/shading-shading_phong.trace").string();
    const std::string aliases = (test::source_dir() / "traces/scenes/gl-aliases.trace").string();
    const std::string queries = (test::source_dir() / "traces/scenes/queries.trace").string();
    const std::vector<std::pair<std::string, std::vector<std::string>>> runs = {
        {aliases, {"sim.fidelity=functional"}},
        {aliases, {"sim.fidelity=approximate"}},
        {phong, {"sim.fidelity=functional"}},
        {phong, {"sim.fidelity=approximate"}},
        {phong, {"sim.fidelity=detailed", "sim.sampling=frames", "sim.sample_frames=2"}},
        {phong, {"sim.fidelity=detailed", "sim.sampling=draws"}},
        // Timing-only sampling: a frame left unrendered (null counters, its
        // queries' results null) among frames of queries.
        {queries, {"sim.fidelity=detailed", "sim.sampling=frames", "sim.sample_frames=2", "none"}},
    };
    // SystemC runs one simulation per process: each run in a child of its own.
    auto in_child = [](const std::function<void()>& fn) {
        std::fflush(nullptr);
        const pid_t pid = fork();
        if (pid == 0) {
            try {
                fn();
                std::fflush(nullptr);
                _exit(0);
            } catch (const std::exception& e) {
                std::fprintf(stderr, "%s\n", e.what());
                _exit(1);
            }
        }
        int status = 0;
        waitpid(pid, &status, 0);
        return WIFEXITED(status) && WEXITSTATUS(status) == 0;
    };
    auto slurp_file = [](const fs::path& p) {
        std::ifstream in(p, std::ios::binary);
        std::stringstream ss;
        ss << in.rdbuf();
        return ss.str();
    };
    for (const auto& [trace, sets] : runs) {
        std::string what = fs::path(trace).filename().string();
        for (const auto& a : sets) what += " " + a;
        auto options = [&] {
            app::SimulationOptions o;
            o.trace = trace;
            for (const auto& a : sets)
                if (a == "none")
                    o.no_frames = true;  // --frames none
                else
                    config::set(o.config, a);
            return o;
        };
        // The run that keeps everything, and its report built whole.
        ASSERT_TRUE(in_child([&] {
            app::Simulation whole(options());
            whole.run();
            app::write_json((dir / "whole.json").string(), whole.report());
            std::ofstream(dir / "whole.txt") << whole.functional().draws().size() << " "
                                             << whole.functional().draws().released();
        })) << what;
        // The run that streams, and what it let go: the draws held, the
        // timing's draws held, and whether reading a released one fails;
        // at one thread it writes the entries itself, at more a host thread
        // of its own serializes and writes them.
        for (const uint32_t threads : {1u, 3u}) {
            const std::string with = what + " threads " + std::to_string(threads);
            ASSERT_TRUE(in_child([&] {
                app::SimulationOptions so = options();
                so.threads = threads;
                so.report = (dir / "streamed.json").string();
                app::Simulation streamed(std::move(so));
                streamed.run();
                streamed.write_report((dir / "streamed.json").string());
                const auto& d = streamed.functional().draws();
                bool refused = false;
                try {
                    (void)d[0].call_no;
                } catch (const Error&) {
                    refused = true;
                }
                std::ofstream(dir / "streamed.txt")
                    << d.size() << " " << d.released() << " "
                    << (streamed.timing() ? streamed.timing()->draws().released() : d.released())
                    << " " << refused;
            })) << with;
            size_t draws = 0, whole_released = 1, released = 0, timing_released = 0,
                   streamed_draws = 0;
            bool refused = false;
            std::ifstream(dir / "whole.txt") >> draws >> whole_released;
            std::ifstream(dir / "streamed.txt") >> streamed_draws >> released >> timing_released >>
                refused;
            EXPECT_GT(draws, 0u) << with;
            EXPECT_EQ(whole_released, 0u) << with;
            EXPECT_EQ(streamed_draws, draws) << with;
            EXPECT_EQ(released, draws) << with << ": every draw of a presented frame let go";
            EXPECT_EQ(timing_released, draws) << with;
            EXPECT_TRUE(refused) << with << ": a released draw read by mistake is an error";
            EXPECT_FALSE(fs::exists(dir / "streamed.json.frames")) << with;
            const std::string a = slurp_file(dir / "streamed.json"),
                              b = slurp_file(dir / "whole.json");
            EXPECT_GT(a.size(), 1000u) << with;
            EXPECT_TRUE(a == b) << with << ": the streamed report differs (" << a.size()
                                << " against " << b.size() << " bytes)";
        }
    }
}

}  // namespace gpusim::test
