// The SystemC GPU end to end, through the gpusim command line (one
// simulation per process): determinism, frames unchanged by timing under
// every config, and the direction and size of the effects an architect
// would expect on synthetic traces bound by one block.

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "support/paths.hpp"
#include "support/synthetic.hpp"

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
    const fs::path d = fs::path(::testing::TempDir()) / "gpusim_timing" / name;
    fs::remove_all(d);
    fs::create_directories(d);
    return d;
}

// Runs gpusim run; returns its report.
nlohmann::json run(const std::string& trace, const fs::path& out, const std::string& args) {
    const std::string cmd = std::string(GPUSIM_BINARY) + " run " + trace + " -o " + out.string() + " -q " + args + " > " +
                            (out / "log.txt").string() + " 2>&1";
    const int rc = std::system(cmd.c_str());
    EXPECT_EQ(rc, 0) << cmd << "\n" << slurp(out / "log.txt");
    if (rc != 0) return {};
    return nlohmann::json::parse(slurp(out / "report.json"));
}

uint64_t frame_cycles(const nlohmann::json& r, size_t frame) {
    return r.at("frames").at(frame).at("timing").at("core_cycles").get<uint64_t>();
}

TEST(Timing, TwoRunsGiveIdenticalReportsAndFrames) {
    const fs::path a = scratch("det_a"), b = scratch("det_b");
    const std::string trace = (source_dir() / "traces/programs/es2gears.trace").string();
    run(trace, a, "");
    run(trace, b, "");
    EXPECT_EQ(slurp(a / "report.json"), slurp(b / "report.json"));
    for (const auto& e : fs::directory_iterator(a / "frames"))
        EXPECT_EQ(slurp(e.path()), slurp(b / "frames" / e.path().filename())) << e.path();
}

TEST(Timing, ReportHasTheDocumentedTimingLayout) {
    const fs::path d = scratch("layout");
    const nlohmann::json r = run((source_dir() / "traces/glmark2/texture-texture-filter_mipmap.trace").string(), d, "");
    ASSERT_TRUE(r.contains("timing"));
    EXPECT_EQ(r["schema"], "gpusim-report");
    EXPECT_EQ(r["version"], 2);
    for (const nlohmann::json* t : {&r["timing"], &r["frames"][0]["timing"], &r["frames"][0]["draws"][0]["timing"]}) {
        EXPECT_GT((*t)["core_cycles"].get<uint64_t>(), 0u);
        for (const char* b : {"cp", "vertex_fetch", "shader", "texture", "clip", "raster", "rop", "l2", "dram"}) {
            ASSERT_TRUE((*t)["blocks"].contains(b)) << b;
            const auto& x = (*t)["blocks"][b];
            EXPECT_TRUE(x.contains("busy") && x.contains("stall") && x.contains("idle") && x.contains("utilisation")) << b;
        }
        EXPECT_FALSE((*t)["bottleneck"].get<std::string>().empty());
        EXPECT_GT((*t)["bandwidth"]["dram_peak_gbps"].get<double>(), 0.0);
    }
    // Each block's busy + stalls + idle is the frame's length in its clock.
    const auto& f = r["frames"][1]["timing"];
    const auto& rop = f["blocks"]["rop"];
    uint64_t sum = rop["busy"].get<uint64_t>() + rop["idle"].get<uint64_t>();
    for (const auto& [k, v] : rop["stall"].items()) sum += v.get<uint64_t>();
    EXPECT_EQ(sum, f["core_cycles"].get<uint64_t>());
    EXPECT_GT(f["texture"]["trilinear"]["texels"].get<uint64_t>(), 0u) << "the mipmap scene filters trilinear";
    EXPECT_GT(f["bandwidth"]["l2_bytes"]["texture"].get<uint64_t>(), 0u);
}

// The sensitivity tests use the default GPU with a narrow LPDDR4 interface,
// so that the texture scene is bound by DRAM and the loop scene by the cores.
const std::string kBase = "--set dram.preset=lpddr4-3200 --set dram.channels=1";

// Written once per test process, in a folder of the test's own (CTest runs
// the tests in parallel processes).
struct Scenes {
    std::string bandwidth, shader;
    Scenes() {
        const fs::path d = scratch(std::string("scenes_") + ::testing::UnitTest::GetInstance()->current_test_info()->name());
        bandwidth = (d / "bandwidth.trace").string();
        shader = (d / "shader.trace").string();
        write_bandwidth_scene(bandwidth);
        write_shader_scene(shader);
    }
};
const Scenes& scenes() {
    static Scenes s;
    return s;
}

TEST(Sensitivity, BottlenecksAreWhereTheScenesPutThem) {
    const auto bw = run(scenes().bandwidth, scratch("bn_bw"), kBase);
    const auto sh = run(scenes().shader, scratch("bn_sh"), kBase);
    EXPECT_EQ(bw["frames"][1]["timing"]["bottleneck"], "dram");
    EXPECT_EQ(sh["frames"][1]["timing"]["bottleneck"], "shader");
}

TEST(Sensitivity, DoublingDramBandwidthShortensABandwidthBoundFrameOnly) {
    const double bw1 = double(frame_cycles(run(scenes().bandwidth, scratch("bw1"), kBase), 1));
    const double bw2 = double(frame_cycles(run(scenes().bandwidth, scratch("bw2"), kBase + " --set dram.channels=2"), 1));
    const double sh1 = double(frame_cycles(run(scenes().shader, scratch("sh1"), kBase), 1));
    const double sh2 = double(frame_cycles(run(scenes().shader, scratch("sh2"), kBase + " --set dram.channels=2"), 1));
    EXPECT_LT(bw2 / bw1, 0.75) << "bandwidth-bound frame: " << bw1 << " -> " << bw2 << " cycles";
    EXPECT_GT(bw2 / bw1, 0.45) << "no better than twice as fast";
    EXPECT_GT(sh2 / sh1, 0.97) << "shader-bound frame: " << sh1 << " -> " << sh2 << " cycles";
}

TEST(Sensitivity, DoublingTheCoresShortensAShaderBoundFrameOnly) {
    const double sh1 = double(frame_cycles(run(scenes().shader, scratch("c_sh1"), kBase + " --set gpu.cores=2"), 1));
    const double sh2 = double(frame_cycles(run(scenes().shader, scratch("c_sh2"), kBase + " --set gpu.cores=4"), 1));
    const double bw1 = double(frame_cycles(run(scenes().bandwidth, scratch("c_bw1"), kBase + " --set gpu.cores=2"), 1));
    const double bw2 = double(frame_cycles(run(scenes().bandwidth, scratch("c_bw2"), kBase + " --set gpu.cores=4"), 1));
    EXPECT_LT(sh2 / sh1, 0.65) << "shader-bound frame: " << sh1 << " -> " << sh2 << " cycles";
    EXPECT_GT(sh2 / sh1, 0.45);
    EXPECT_GT(bw2 / bw1, 0.9) << "bandwidth-bound frame: " << bw1 << " -> " << bw2 << " cycles";
}

TEST(Sensitivity, TrilinearMovesMoreTextureBytesThanBilinearWhenMinified) {
    // Bilinear here is GL_LINEAR_MIPMAP_NEAREST (one level), trilinear
    // GL_LINEAR_MIPMAP_LINEAR (two levels) on the same minified texture.
    const fs::path d = fs::path(::testing::TempDir()) / "gpusim_timing";
    fs::create_directories(d);
    const std::string bi = (d / "bilinear.trace").string(), tri = (d / "trilinear.trace").string();
    write_minified_scene(bi, GL_LINEAR_MIPMAP_NEAREST);
    write_minified_scene(tri, GL_LINEAR_MIPMAP_LINEAR);
    const auto a = run(bi, scratch("bi"), "")["frames"][1]["timing"];
    const auto b = run(tri, scratch("tri"), "")["frames"][1]["timing"];
    const uint64_t bi_texels = a["texture"]["bilinear"]["texels"].get<uint64_t>();
    const uint64_t tri_texels = b["texture"]["trilinear"]["texels"].get<uint64_t>();
    EXPECT_GT(bi_texels, 0u);
    EXPECT_NEAR(double(tri_texels) / double(bi_texels), 2.0, 0.05) << "eight texels a lookup against four";
    const uint64_t bi_l1 = a["bandwidth"]["l1_bytes"]["texture"].get<uint64_t>();
    const uint64_t tri_l1 = b["bandwidth"]["l1_bytes"]["texture"].get<uint64_t>();
    EXPECT_GT(double(tri_l1), 1.3 * double(bi_l1)) << bi_l1 << " vs " << tri_l1 << " bytes through the texture L1s";
    const uint64_t bi_busy = a["blocks"]["texture"]["busy"].get<uint64_t>(), tri_busy = b["blocks"]["texture"]["busy"].get<uint64_t>();
    EXPECT_GT(double(tri_busy), 1.5 * double(bi_busy)) << "trilinear filters at half the bilinear rate";
}

// Frames do not depend on timing: every committed trace, under every
// built-in config and both timing fidelities, draws exactly what the
// functional model draws (which the frame tests hold to the Mesa envelope).
class PresetFrames : public ::testing::TestWithParam<ManifestEntry> {};

TEST_P(PresetFrames, IdenticalToTheFunctionalModel) {
    const ManifestEntry& t = GetParam();
    const std::string trace = t.trace.string();
    const fs::path base = scratch(t.name + "_functional");
    run(trace, base, "--fidelity functional");
    for (const std::string args : {"", "-c tiny", "-c mobile", "-c desktop", "--fidelity approximate"}) {
        const fs::path out = scratch(t.name + "_preset");
        const auto r = run(trace, out, args);
        ASSERT_TRUE(r.contains("timing")) << args;
        size_t n = 0;
        for (const auto& e : fs::directory_iterator(base / "frames")) {
            EXPECT_EQ(slurp(e.path()), slurp(out / "frames" / e.path().filename())) << t.name << " " << e.path().filename() << " with '" << args << "'";
            ++n;
        }
        EXPECT_EQ(int(n), t.frames) << args;
    }
}

INSTANTIATE_TEST_SUITE_P(Committed, PresetFrames, ::testing::ValuesIn(committed_traces()),
                         [](const auto& info) { return test_name(info.param.name); });

}  // namespace
}  // namespace gpusim::test
