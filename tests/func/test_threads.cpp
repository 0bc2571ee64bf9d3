// The functional core on more than one host thread (`gpusim run
// --threads`): the pool itself, and whole captures whose frames and
// report.json must be the same, byte for byte, at 1, 2 and 7 threads.

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <atomic>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "app/simulation.hpp"
#include "common/background.hpp"
#include "func/workers.hpp"
#include "support/paths.hpp"

using namespace gpusim;

TEST(WorkerPool, RunsEveryPieceOnceOnAWorkerItHas) {
    for (uint32_t threads : {1u, 2u, 7u}) {
        func::WorkerPool pool(threads);
        EXPECT_EQ(pool.size(), threads);
        std::vector<std::atomic<int>> runs(1000);
        std::atomic<bool> worker_in_range{true};
        for (int round = 0; round < 3; ++round)
            pool.run(runs.size(), [&](size_t i, uint32_t worker) {
                ++runs[i];
                if (worker >= threads) worker_in_range = false;
            });
        for (size_t i = 0; i < runs.size(); ++i) ASSERT_EQ(runs[i].load(), 3) << "piece " << i;
        EXPECT_TRUE(worker_in_range.load());
    }
}

TEST(WorkerPool, RethrowsTheErrorOfTheLowestPieceThatFailed) {
    // A serial run stops at the first failing piece; so that errors read the
    // same at any thread count, the pool reports that one.
    func::WorkerPool pool(4);
    try {
        pool.run(600, [](size_t i, uint32_t) {
            if (i == 17 || i == 400 || i == 599)
                throw std::runtime_error("piece " + std::to_string(i));
        });
        FAIL() << "no error";
    } catch (const std::runtime_error& e) {
        EXPECT_STREQ(e.what(), "piece 17");
    }
    // And the pool still works afterwards.
    std::atomic<size_t> sum{0};
    pool.run(100, [&](size_t i, uint32_t) { sum += i; });
    EXPECT_EQ(sum.load(), 4950u);
}

// start() hands the pieces out and returns: the caller works meanwhile (a
// draw rasterizes its next round while the last one shades), and wait()
// has it take what is left, then rethrows the lowest failed piece's error.
TEST(WorkerPool, StartReturnsAtOnceAndWaitFinishesEveryPiece) {
    for (uint32_t threads : {1u, 2u, 7u}) {
        func::WorkerPool pool(threads);
        std::atomic<bool> caller_went_on{false};
        std::atomic<int> saw_caller{0};
        std::vector<std::atomic<int>> runs(500);
        pool.start(runs.size(), [&](size_t i, uint32_t) {
            // The first piece a helper takes waits (up to 20 s) for the
            // caller to get past start().
            if (i == 0)
                for (int k = 0; k < 20000 && !caller_went_on; ++k)
                    std::this_thread::sleep_for(std::chrono::milliseconds(1));
            saw_caller += caller_went_on ? 1 : 0;
            ++runs[i];
        });
        caller_went_on = true;
        pool.wait();
        for (size_t i = 0; i < runs.size(); ++i) ASSERT_EQ(runs[i].load(), 1) << "piece " << i;
        // With no helper thread every piece runs in wait(), after the
        // caller went on; with helpers, piece 0 waited for it.
        EXPECT_GE(saw_caller.load(), 1) << threads;
        pool.start(300, [](size_t i, uint32_t) {
            if (i == 40 || i == 250) throw std::runtime_error("piece " + std::to_string(i));
        });
        try {
            pool.wait();
            ADD_FAILURE() << "no error at " << threads << " threads";
        } catch (const std::runtime_error& e) {
            EXPECT_STREQ(e.what(), "piece 40");
        }
        std::atomic<size_t> sum{0};
        pool.run(100, [&](size_t i, uint32_t) { sum += i; });
        EXPECT_EQ(sum.load(), 4950u);
    }
}

// The ordered job queue that writes PNGs and report entries: jobs run one
// after another in the order given, on its thread (or at once without one);
// finish() waits for all of them and rethrows the first error, and no job
// after a failed one runs.
TEST(Background, RunsJobsInOrderAndRethrowsTheFirstError) {
    for (const bool background : {false, true}) {
        std::vector<int> done;
        std::thread::id ran_on;
        {
            Background jobs(background, 2);
            for (int i = 0; i < 100; ++i)
                jobs.run([&, i] {
                    done.push_back(i);
                    ran_on = std::this_thread::get_id();
                });
            jobs.finish();
            ASSERT_EQ(done.size(), 100u) << background;
            for (int i = 0; i < 100; ++i) EXPECT_EQ(done[size_t(i)], i) << background;
            EXPECT_EQ(ran_on != std::this_thread::get_id(), background);
            if (!background) continue;
            done.clear();
            jobs.run([&] { done.push_back(1); });
            jobs.run([] { throw std::runtime_error("the first"); });
            jobs.run([] { throw std::runtime_error("the second"); });
            jobs.run([&] { done.push_back(4); });
            try {
                jobs.finish();
                ADD_FAILURE() << "no error rethrown";
            } catch (const std::runtime_error& e) {
                EXPECT_STREQ(e.what(), "the first");
            }
            EXPECT_EQ(done, std::vector<int>{1});
            jobs.finish();  // the error was taken: nothing more to report
        }
    }
}

TEST(WorkerPool, RefusesZeroThreads) {
    EXPECT_THROW(func::WorkerPool(0), std::exception);
}

namespace {

struct Collect final : func::FrameSink {
    std::vector<func::Image> frames;
    void frame(uint32_t, func::Image img) override { frames.push_back(std::move(img)); }
};

struct Outcome {
    std::string report;
    std::vector<std::string> frames;  // rows of RGB bytes, or the PNG files
};

std::string slurp(const std::filesystem::path& p) {
    std::ifstream in(p, std::ios::binary);
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
}

// Through `gpusim run`, in a process of its own (SystemC runs once per
// process): report.json and frames/ as written.
Outcome run_cli(const std::string& trace, const std::vector<std::string>& sets, uint32_t threads,
                bool every_warp_handed) {
    const auto dir = std::filesystem::temp_directory_path() /
                     ("gpusim-threads-" + std::to_string(threads) + "-" +
                      std::filesystem::path(trace).stem().string());
    std::filesystem::remove_all(dir);
    std::string cmd = std::string(GPUSIM_BINARY) + " run " + trace + " -q -o " + dir.string() +
                      " --threads " + std::to_string(threads);
    for (const auto& s : sets) cmd += " --set " + s;
    EXPECT_EQ(std::system((cmd + " > /dev/null").c_str()), 0) << cmd;
    Outcome out{slurp(dir / "report.json"), {}};
    for (uint32_t f = 0;; ++f) {
        char name[32];
        std::snprintf(name, sizeof name, "frame_%04u.png", f);
        if (!std::filesystem::exists(dir / "frames" / name)) break;
        out.frames.push_back(slurp(dir / "frames" / name));
    }
    const auto host = nlohmann::json::parse(slurp(dir / "host.json"));
    EXPECT_EQ(host.at("threads").get<uint32_t>(), threads);
    // At a timing level with helpers, the vertex batches and fragment warps
    // the cores ran go through the hand-over (shaded ahead, or on the
    // simulation thread when their core needed them first), except each
    // draw's first vertex batch, those of tessellated draws, geometry shaders
    // and draws sampling their own target, and frames frame sampling runs on
    // the functional core alone.
    const auto report = nlohmann::json::parse(out.report);
    if (threads > 1 && report.contains("timing") && report.at("sampling").at("method") == "none") {
        EXPECT_TRUE(host.contains("warps_shaded_ahead")) << cmd;
        const uint64_t handed = host.value("warps_shaded_ahead", uint64_t(0)) +
                                host.value("warps_shaded_when_needed", uint64_t(0));
        const auto& tot = report.at("totals");
        uint64_t warps = tot.at("vs_warps").get<uint64_t>() + tot.at("ps_warps").get<uint64_t>();
        for (const auto& f : report.at("frames"))
            for (const auto& d : f.at("draws"))
                if (d.at("counters").at("vs_warps").get<uint64_t>() > 0) --warps;
        if (every_warp_handed)
            EXPECT_EQ(handed, warps) << cmd;
        else
            EXPECT_LE(handed, warps) << cmd;
        // Fragment warps whose ROP a helper ran (how many depends on the
        // host's timing; the results do not).
        EXPECT_TRUE(host.contains("warps_rop_ahead")) << cmd;
        EXPECT_LE(host.value("warps_rop_ahead", uint64_t(0)), tot.at("ps_warps").get<uint64_t>())
            << cmd;
    }
    std::filesystem::remove_all(dir);
    return out;
}

Outcome run(const std::string& trace, const std::vector<std::string>& sets, uint32_t threads) {
    Collect frames;
    app::SimulationOptions o;
    o.trace = trace;
    for (const auto& s : sets) config::set(o.config, s);
    o.frame_sink = &frames;
    o.threads = threads;
    app::Simulation sim(std::move(o));
    sim.run();
    EXPECT_EQ(sim.params().functional.threads, threads);
    Outcome out{sim.report().dump(), {}};
    for (const auto& f : frames.frames) out.frames.emplace_back(f.rgb.begin(), f.rgb.end());
    return out;
}

struct Case {
    const char* name;
    const char* trace;  // under traces/
    std::vector<std::string> sets;
    bool timed = false;  // through gpusim run
    // No tessellation, geometry shader or draw sampling its own target: at a
    // timing level every warp is shaded through the hand-over.
    bool every_warp_handed = false;
};

class SameAtAnyThreadCount : public ::testing::TestWithParam<Case> {};

}  // namespace

TEST_P(SameAtAnyThreadCount, FramesAndReport) {
    const Case& c = GetParam();
    const std::string trace = (test::source_dir() / "traces" / c.trace).string();
    auto go = [&](uint32_t threads) {
        return c.timed ? run_cli(trace, c.sets, threads, c.every_warp_handed)
                       : run(trace, c.sets, threads);
    };
    const Outcome one = go(1);
    ASSERT_FALSE(one.frames.empty());
    ASSERT_FALSE(one.report.empty());
    for (uint32_t threads : {2u, 7u}) {
        const Outcome many = go(threads);
        EXPECT_TRUE(one.report == many.report)
            << c.name << ": report.json differs at " << threads << " threads";
        ASSERT_EQ(one.frames.size(), many.frames.size());
        for (size_t f = 0; f < one.frames.size(); ++f)
            EXPECT_TRUE(one.frames[f] == many.frames[f])
                << c.name << ": frame " << f << " differs at " << threads << " threads";
    }
}

// Textured and blended draws, render to texture and shadow maps, MSAA,
// tessellation (vertex batches before the control shader), fixed function
// and a game's alpha-tested draws (late depth tests: each primitive's
// warps reach the ROP before the next primitive's tests); and a timed run
// with frame sampling, whose skipped frames run on the functional core.
INSTANTIATE_TEST_SUITE_P(
    Captures, SameAtAnyThreadCount,
    ::testing::Values(
        Case{"terrain", "glmark2/terrain.trace", {"sim.fidelity=functional"}},
        Case{"shadow_pcss", "scenes/shadow-pcss.trace", {"sim.fidelity=functional"}},
        Case{"antialiasing_msaa4", "scenes/antialiasing-msaa4.trace", {"sim.fidelity=functional"}},
        Case{"tessellation_terrain_mip",
             "scenes/tessellation-terrain-mip.trace",
             {"sim.fidelity=functional"}},
        Case{"glxgears", "programs/glxgears.trace", {"sim.fidelity=functional"}},
        Case{"stk_mines", "programs/stk-mines.trace", {"sim.fidelity=functional"}},
        Case{"jellyfish_sampled",
             "glmark2/jellyfish.trace",
             {"sim.fidelity=approximate", "sim.sampling=frames"},
             true},
        // At the timing levels vertex batches and fragment warps are shaded
        // ahead of the timing model by the other threads
        // (gpu/common/shade_ahead.hpp).
        Case{"shadow_pcss_approximate",
             "scenes/shadow-pcss.trace",
             {"sim.fidelity=approximate"},
             true,
             true},
        Case{"antialiasing_msaa4_detailed",
             "scenes/antialiasing-msaa4.trace",
             {"sim.fidelity=detailed"},
             true,
             true},
        Case{"tessellation_terrain_mip_approximate",
             "scenes/tessellation-terrain-mip.trace",
             {"sim.fidelity=approximate"},
             true},
        Case{"glxgears_adaptive", "programs/glxgears.trace", {"sim.fidelity=adaptive"}, true, true},
        Case{"stk_mines_approximate",
             "programs/stk-mines.trace",
             {"sim.fidelity=approximate"},
             true,
             true}),
    [](const ::testing::TestParamInfo<Case>& i) { return std::string(i.param.name); });
