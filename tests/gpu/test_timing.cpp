// The SystemC GPU end to end, through the gpusim command line (one
// simulation per process): determinism, frames unchanged by timing under
// every config, and the direction and size of the effects an architect
// would expect on synthetic traces bound by one block.

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "func/png.hpp"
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

fs::path scratch_path(const std::string& name) {
    return fs::path(::testing::TempDir()) / "gpusim_timing" / name;
}

std::string app_frame(size_t i) {
    char b[32];
    std::snprintf(b, sizeof b, "frame_%04zu.png", i);
    return b;
}

fs::path scratch(const std::string& name) {
    const fs::path d = fs::path(::testing::TempDir()) / "gpusim_timing" / name;
    fs::remove_all(d);
    fs::create_directories(d);
    return d;
}

// Runs gpusim run; returns its report.
nlohmann::json run(const std::string& trace, const fs::path& out, const std::string& args) {
    const std::string cmd = std::string(GPUSIM_BINARY) + " run " + trace + " -o " + out.string() +
                            " -q " + args + " > " + (out / "log.txt").string() + " 2>&1";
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
    const nlohmann::json r =
        run((source_dir() / "traces/glmark2/texture-texture-filter_mipmap.trace").string(), d, "");
    ASSERT_TRUE(r.contains("timing"));
    EXPECT_EQ(r["schema"], "gpusim-report");
    EXPECT_EQ(r["version"], 3);
    for (const nlohmann::json* t :
         {&r["timing"], &r["frames"][0]["timing"], &r["frames"][0]["draws"][0]["timing"]}) {
        EXPECT_GT((*t)["core_cycles"].get<uint64_t>(), 0u);
        for (const char* b :
             {"cp", "vertex_fetch", "shader", "texture", "clip", "raster", "rop", "l2", "dram"}) {
            ASSERT_TRUE((*t)["blocks"].contains(b)) << b;
            const auto& x = (*t)["blocks"][b];
            EXPECT_TRUE(x.contains("busy") && x.contains("stall") && x.contains("idle") &&
                        x.contains("utilisation"))
                << b;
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
    EXPECT_GT(f["texture"]["trilinear"]["texels"].get<uint64_t>(), 0u)
        << "the mipmap scene filters trilinear";
    EXPECT_GT(f["bandwidth"]["l2_bytes"]["texture"].get<uint64_t>(), 0u);
}

// The sensitivity tests use the default GPU with a narrow LPDDR4 interface,
// so that the texture scene is bound by DRAM and the loop scene by the cores.
const std::string kBase = "--fidelity detailed --set dram.preset=lpddr4-3200 --set dram.channels=1";

// Written once per test process, in a folder of the test's own (CTest runs
// the tests in parallel processes).
struct Scenes {
    std::string bandwidth, shader;
    Scenes() {
        const fs::path d = scratch(std::string("scenes_") +
                                   ::testing::UnitTest::GetInstance()->current_test_info()->name());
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

// Issue 6: "The top level instantiates only the blocks a trace uses, and the
// report lists what it built. A program without texture instructions sends
// nothing to the texture unit." The shader scene's programs declare no sampler.
TEST(Topology, BuildsTextureUnitsOnlyForATraceThatSamplesTextures) {
    const auto has = [](const nlohmann::json& r, const std::string& name) {
        for (const auto& b : r.at("blocks_built"))
            if (b == name) return true;
        return false;
    };
    const auto sh = run(scenes().shader, scratch("topo_sh"), "--set gpu.cores=2");
    const auto bw = run(scenes().bandwidth, scratch("topo_bw"), "--set gpu.cores=2");
    for (const std::string core : {"core0", "core1"}) {
        EXPECT_TRUE(has(sh, core));
        EXPECT_TRUE(has(bw, core));
        EXPECT_FALSE(has(sh, core + "_tex")) << "no sampler in the shader scene";
        EXPECT_FALSE(has(sh, core + "_tex_l1"));
        EXPECT_TRUE(has(bw, core + "_tex")) << "the bandwidth scene samples textures";
        EXPECT_TRUE(has(bw, core + "_tex_l1"));
    }
    EXPECT_FALSE(has(sh, "core2")) << "gpu.cores=2 builds two cores";
    EXPECT_FALSE(sh["timing"]["blocks"].contains("texture"));
    EXPECT_TRUE(bw["timing"]["blocks"].contains("texture"));
    EXPECT_TRUE(has(sh, "dram.ch0") && has(sh, "l2") && has(sh, "rop") && has(sh, "raster"));
    const auto fn = run(scenes().shader, scratch("topo_fn"), "--fidelity functional");
    EXPECT_TRUE(fn["blocks_built"].empty()) << "the functional level builds no SystemC blocks";
}

// Issue 19: "One function builds the GPU for a config and a trace's needs,
// and records each edge in a Topology that prints itself (--topology)": the
// printout names every block the report says was built, every connection
// is between blocks it names, and the DRAM it describes is the level's.
TEST(Topology, PrintsTheBlocksItBuiltTheirConnectionsAndTheLevelsDram) {
    const fs::path d = fs::path(::testing::TempDir()) / "gpusim_timing";
    fs::create_directories(d);
    const std::string tess = (d / "tess_topology.trace").string();
    write_tessellation_scene(tess, 3.0f);
    struct Case {
        std::string trace, args, dram;
        bool tessellator;
    };
    for (const Case& c :
         {Case{scenes().shader, "--fidelity approximate", "row-outcome latency", false},
          Case{scenes().bandwidth, "--fidelity detailed", "bank timing", false},
          Case{tess, "--fidelity adaptive", "chosen per draw", true}}) {
        const fs::path out = scratch("topology_print");
        const auto r = run(c.trace, out, c.args + " --topology");
        ASSERT_FALSE(r.is_null()) << c.args;
        const std::string text = slurp(out / "log.txt");
        const size_t conn = text.find("connections:");
        ASSERT_NE(conn, std::string::npos) << text;
        const std::string blocks = text.substr(0, conn);
        // Every block built, other than the parts a block holds (texture
        // units and L1s, DRAM channels), is listed.
        for (const auto& b : r.at("blocks_built")) {
            const std::string name = b.get<std::string>();
            if (name.find("_tex") != std::string::npos || name.rfind("dram.ch", 0) == 0 ||
                name == "vertex_l1")
                continue;
            EXPECT_NE(blocks.find("  " + name + " "), std::string::npos) << name << "\n" << text;
        }
        EXPECT_NE(blocks.find(c.dram), std::string::npos) << c.args << "\n" << text;
        EXPECT_EQ(blocks.find("  tessellator ") != std::string::npos, c.tessellator) << text;
        if (!c.tessellator) {
            EXPECT_NE(text.find("tessellator: the trace draws no patches"), std::string::npos);
        }
        // Each connection joins blocks of the list (or the cores, together).
        std::istringstream lines(text.substr(conn));
        std::string line;
        std::getline(lines, line);
        while (std::getline(lines, line) && line.rfind("  ", 0) == 0) {
            const size_t arrow = line.find(" -> ");
            ASSERT_NE(arrow, std::string::npos) << line;
            const std::string from = line.substr(2, arrow - 2);
            const std::string to = line.substr(arrow + 4, line.find("  ", arrow + 4) - arrow - 4);
            for (const std::string& end : {from, to}) {
                if (end == "cores" || end.find(',') != std::string::npos) continue;
                EXPECT_NE(blocks.find("  " + end + " "), std::string::npos) << line;
            }
        }
    }
}

// Issue 7: the tessellator is a block of its own, built only for a trace
// that draws patches, and "the tessellator's counters equal the numbers of
// points and primitives the functional core generated".
TEST(Tessellation, TheTessellatorCountsWhatTheFunctionalCoreGenerated) {
    const fs::path d = fs::path(::testing::TempDir()) / "gpusim_timing";
    fs::create_directories(d);
    const std::string trace = (d / "tess5.trace").string();
    write_tessellation_scene(trace, 5.0f);
    for (const std::string fidelity : {"approximate", "detailed"}) {
        const auto r = run(trace, scratch("tess_counts_" + fidelity), "--fidelity " + fidelity);
        ASSERT_FALSE(r.is_null());
        bool built = false;
        for (const auto& b : r.at("blocks_built")) built |= b == "tessellator";
        EXPECT_TRUE(built);
        const auto& st = r.at("timing").at("statistics");
        const auto& tot = r.at("totals");
        // Two patches a frame, two frames. At level 5 the specification's
        // construction makes rings of 15, 9 and 3 points, and 24 + 12
        // triangles between them plus the innermost one: 27 and 37 a patch.
        EXPECT_EQ(tot.at("ts_patches").get<uint64_t>(), 4u);
        EXPECT_EQ(tot.at("ts_domain_points").get<uint64_t>(), 4u * 27u);
        EXPECT_EQ(tot.at("ts_primitives").get<uint64_t>(), 4u * 37u);
        EXPECT_EQ(st.at("tessellator.patches").get<uint64_t>(),
                  tot.at("ts_patches").get<uint64_t>());
        EXPECT_EQ(st.at("tessellator.domain_points").get<uint64_t>(),
                  tot.at("ts_domain_points").get<uint64_t>());
        EXPECT_EQ(st.at("tessellator.primitives").get<uint64_t>(),
                  tot.at("ts_primitives").get<uint64_t>());
        // The report leaves out statistics that stayed zero.
        EXPECT_EQ(st.value("tessellator.discarded", uint64_t(0)),
                  tot.at("ts_discarded").get<uint64_t>());
        EXPECT_EQ(st.at("tessellator.evaluation_batches").get<uint64_t>(),
                  tot.at("tes_warps").get<uint64_t>());
        EXPECT_EQ(st.at("tessellator.control_warps").get<uint64_t>(),
                  tot.at("tcs_warps").get<uint64_t>());
        EXPECT_EQ(tot.at("tes_invocations").get<uint64_t>(),
                  tot.at("ts_domain_points").get<uint64_t>());
        EXPECT_EQ(tot.at("tcs_invocations").get<uint64_t>(),
                  3u * tot.at("ts_patches").get<uint64_t>());
        EXPECT_EQ(tot.at("c_invocations").get<uint64_t>(), tot.at("ts_primitives").get<uint64_t>())
            << "every generated triangle reaches clipping";
        EXPECT_GT(r.at("timing").at("blocks").at("tessellator").at("busy").get<uint64_t>(), 0u);
    }
    const auto sh = run(scenes().shader, scratch("tess_none"), "--set gpu.cores=2");
    for (const auto& b : sh.at("blocks_built"))
        EXPECT_NE(b, "tessellator") << "no patches, no tessellator";
}

// Issue 17 (piglit's vs-tes-*, *-no-tcs): desktop GL tessellates without a
// control shader. The input patch goes to the primitive generator as it is,
// at the default levels glPatchParameterfv set (GL 4.6 §10.1.15, §11.2.2):
// level 5 everywhere makes the same 27 points and 37 triangles a patch as
// the control shader that writes 5, and the same pixels, at every level.
// No control warp runs.
TEST(Tessellation, WithoutAControlShaderThePatchIsTessellatedAtTheDefaultLevels) {
    const fs::path d = fs::path(::testing::TempDir()) / "gpusim_timing";
    fs::create_directories(d);
    const std::string with = (d / "tess_tcs5.trace").string(),
                      without = (d / "tess_no_tcs5.trace").string();
    write_tessellation_scene(with, 5.0f);
    write_tessellation_scene(without, 5.0f, 2, false);
    const fs::path ref = scratch("tess_tcs_functional");
    ASSERT_FALSE(run(with, ref, "--fidelity functional").is_null());
    for (const std::string fidelity : {"functional", "approximate", "detailed"}) {
        const fs::path out = scratch("tess_no_tcs_" + fidelity);
        const auto r = run(without, out, "--fidelity " + fidelity);
        ASSERT_FALSE(r.is_null()) << fidelity;
        const auto& tot = r.at("totals");
        EXPECT_EQ(tot.at("ts_patches").get<uint64_t>(), 4u) << fidelity;
        EXPECT_EQ(tot.at("ts_domain_points").get<uint64_t>(), 4u * 27u) << fidelity;
        EXPECT_EQ(tot.at("ts_primitives").get<uint64_t>(), 4u * 37u) << fidelity;
        EXPECT_EQ(tot.value("tcs_warps", uint64_t(0)), 0u) << fidelity;
        EXPECT_EQ(tot.value("tcs_invocations", uint64_t(0)), 0u) << fidelity;
        EXPECT_EQ(tot.at("tes_invocations").get<uint64_t>(), 4u * 27u) << fidelity;
        if (fidelity != "functional") {
            const auto& st = r.at("timing").at("statistics");
            EXPECT_EQ(st.value("tessellator.control_warps", uint64_t(0)), 0u);
            EXPECT_EQ(st.at("tessellator.domain_points").get<uint64_t>(), 4u * 27u);
        }
        for (int k = 0; k < 2; ++k) {
            const std::string frame = "frames/frame_000" + std::to_string(k) + ".png";
            EXPECT_EQ(slurp(out / frame), slurp(ref / frame)) << fidelity << " " << frame;
        }
    }
}

// Issue 17: "geometry shaders on the shader cores, timed like the other
// stages, with their own counters and a place in the report and the
// topology". The geometry front end is built only for a trace with a
// geometry shader; its figures and the cores' agree with what the
// functional core counted, and every level draws the same frames.
TEST(Geometry, TheFrontEndAndTheCoresCountWhatTheFunctionalCoreShaded) {
    const fs::path d = fs::path(::testing::TempDir()) / "gpusim_timing";
    fs::create_directories(d);
    const std::string trace = (d / "geometry.trace").string();
    write_geometry_scene(trace);
    const fs::path fout = scratch("geometry_functional");
    const auto f = run(trace, fout, "--fidelity functional");
    ASSERT_FALSE(f.is_null());
    const auto& ftot = f.at("totals");
    // Six points a frame, two frames; two invocations each, each a strip of
    // four vertices: two triangles.
    EXPECT_EQ(ftot.at("gs_invocations").get<uint64_t>(), 2u * 6u * 2u);
    EXPECT_EQ(ftot.at("gs_vertices").get<uint64_t>(), 4u * 2u * 6u * 2u);
    EXPECT_EQ(ftot.at("gs_primitives").get<uint64_t>(), 2u * 2u * 6u * 2u);
    EXPECT_EQ(ftot.at("c_invocations").get<uint64_t>(), ftot.at("gs_primitives").get<uint64_t>())
        << "every emitted triangle reaches clipping";
    EXPECT_EQ(ftot.at("ia_primitives").get<uint64_t>(), 6u * 2u);
    for (const std::string fidelity : {"approximate", "detailed"}) {
        const fs::path out = scratch("geometry_" + fidelity);
        const auto r = run(trace, out, "--fidelity " + fidelity);
        ASSERT_FALSE(r.is_null());
        bool built = false;
        for (const auto& b : r.at("blocks_built")) built |= b == "geometry";
        EXPECT_TRUE(built);
        const auto& st = r.at("timing").at("statistics");
        const auto& tot = r.at("totals");
        EXPECT_EQ(tot, ftot) << "the same functional counters at every level";
        EXPECT_EQ(st.at("geometry.primitives").get<uint64_t>(), 6u * 2u);
        EXPECT_EQ(st.at("geometry.warps").get<uint64_t>(), tot.at("gs_warps").get<uint64_t>());
        uint64_t core_warps = 0;
        for (auto it = st.begin(); it != st.end(); ++it) {
            const std::string& k = it.key();
            if (k.rfind("core", 0) == 0 && k.find('.') != std::string::npos &&
                k.substr(k.find('.')) == ".geometry_warps")
                core_warps += it.value().get<uint64_t>();
        }
        EXPECT_EQ(core_warps, tot.at("gs_warps").get<uint64_t>());
        EXPECT_GT(r.at("timing").at("blocks").at("geometry").at("busy").get<uint64_t>(), 0u);
        for (int k = 0; k < 2; ++k) {
            const std::string frame = "frames/frame_000" + std::to_string(k) + ".png";
            EXPECT_EQ(slurp(out / frame), slurp(fout / frame)) << fidelity << " " << frame;
        }
    }
    const auto sh = run(scenes().shader, scratch("geometry_none"), "--set gpu.cores=2");
    for (const auto& b : sh.at("blocks_built"))
        EXPECT_NE(b, "geometry") << "no geometry shader, no geometry front end";
}

// Issue 7: "raising the tessellation level raises tessellator-bound cycles".
TEST(Sensitivity, RaisingTheTessellationLevelRaisesTessellatorCycles) {
    const fs::path d = fs::path(::testing::TempDir()) / "gpusim_timing";
    fs::create_directories(d);
    std::vector<uint64_t> busy, points, frame;
    for (float level : {4.0f, 16.0f, 48.0f}) {
        const std::string trace =
            (d / ("tess_level" + std::to_string(int(level)) + ".trace")).string();
        write_tessellation_scene(trace, level);
        const auto r = run(trace, scratch("tess_level" + std::to_string(int(level))),
                           "--set tessellator.domain_points_per_clock=0.25");
        ASSERT_FALSE(r.is_null());
        busy.push_back(r["frames"][1]["timing"]["blocks"]["tessellator"]["busy"].get<uint64_t>());
        points.push_back(r["frames"][1]["counters"]["ts_domain_points"].get<uint64_t>());
        frame.push_back(frame_cycles(r, 1));
    }
    for (size_t i = 1; i < busy.size(); ++i) {
        EXPECT_GT(points[i], 4 * points[i - 1])
            << "domain points grow with the square of the level";
        EXPECT_GT(busy[i], 4 * busy[i - 1])
            << "tessellator busy cycles: " << busy[i - 1] << " -> " << busy[i];
        EXPECT_GT(frame[i], frame[i - 1]) << "frame cycles: " << frame[i - 1] << " -> " << frame[i];
    }
    // At a quarter of a point per clock the tessellator spends four cycles on
    // each point it generates.
    EXPECT_GE(busy.back(), 4 * points.back() - 8);
}

TEST(Sensitivity, DoublingDramBandwidthShortensABandwidthBoundFrameOnly) {
    const double bw1 = double(frame_cycles(run(scenes().bandwidth, scratch("bw1"), kBase), 1));
    const double bw2 = double(
        frame_cycles(run(scenes().bandwidth, scratch("bw2"), kBase + " --set dram.channels=2"), 1));
    const double sh1 = double(frame_cycles(run(scenes().shader, scratch("sh1"), kBase), 1));
    const double sh2 = double(
        frame_cycles(run(scenes().shader, scratch("sh2"), kBase + " --set dram.channels=2"), 1));
    EXPECT_LT(bw2 / bw1, 0.75) << "bandwidth-bound frame: " << bw1 << " -> " << bw2 << " cycles";
    EXPECT_GT(bw2 / bw1, 0.45) << "no better than twice as fast";
    EXPECT_GT(sh2 / sh1, 0.97) << "shader-bound frame: " << sh1 << " -> " << sh2 << " cycles";
}

TEST(Fidelity, TheApproximateDramCountsARowOutcomeForEveryBurst) {
    // The approximate DRAM prices each burst by its row outcome, so the row
    // counters it reports are counts of what it charged: every burst is a
    // hit, a miss or a conflict, every miss and conflict an ACT, and a
    // streaming scene's reads mostly find their row open. Reads pay at least
    // CL plus the burst (LPDDR4-3200: RL 28 + BL16 / 2 = 36 tCK).
    const auto r =
        run(scenes().bandwidth, scratch("approx_rows"),
            "--fidelity approximate --set dram.preset=lpddr4-3200 --set dram.channels=1");
    const auto& st = r.at("timing").at("statistics");
    auto v = [&](const char* k) { return st.at(k).get<uint64_t>(); };
    const uint64_t bursts = v("dram.reads") + v("dram.writes");
    ASSERT_GT(bursts, 1000u);
    EXPECT_EQ(v("dram.row_hits") + v("dram.row_misses") + v("dram.row_conflicts"), bursts);
    EXPECT_EQ(v("dram.activates"), v("dram.row_misses") + v("dram.row_conflicts"));
    EXPECT_GT(v("dram.row_hits"), bursts / 2) << "a stream reads its rows in order";
    EXPECT_GE(double(v("dram.read_latency_sum")) / double(v("dram.read_latency_count")), 36.0);
    EXPECT_EQ(v("dram.read_latency_count"), v("dram.reads"));
}

TEST(Sensitivity, DoublingTheCoresShortensAShaderBoundFrameOnly) {
    const double sh1 = double(
        frame_cycles(run(scenes().shader, scratch("c_sh1"), kBase + " --set gpu.cores=2"), 1));
    const double sh2 = double(
        frame_cycles(run(scenes().shader, scratch("c_sh2"), kBase + " --set gpu.cores=4"), 1));
    const double bw1 = double(
        frame_cycles(run(scenes().bandwidth, scratch("c_bw1"), kBase + " --set gpu.cores=2"), 1));
    const double bw2 = double(
        frame_cycles(run(scenes().bandwidth, scratch("c_bw2"), kBase + " --set gpu.cores=4"), 1));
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
    const auto a = run(bi, scratch("bi"), "--fidelity detailed")["frames"][1]["timing"];
    const auto b = run(tri, scratch("tri"), "--fidelity detailed")["frames"][1]["timing"];
    const uint64_t bi_texels = a["texture"]["bilinear"]["texels"].get<uint64_t>();
    const uint64_t tri_texels = b["texture"]["trilinear"]["texels"].get<uint64_t>();
    EXPECT_GT(bi_texels, 0u);
    EXPECT_NEAR(double(tri_texels) / double(bi_texels), 2.0, 0.05)
        << "eight texels a lookup against four";
    const uint64_t bi_l1 = a["bandwidth"]["l1_bytes"]["texture"].get<uint64_t>();
    const uint64_t tri_l1 = b["bandwidth"]["l1_bytes"]["texture"].get<uint64_t>();
    EXPECT_GT(double(tri_l1), 1.3 * double(bi_l1))
        << bi_l1 << " vs " << tri_l1 << " bytes through the texture L1s";
    const uint64_t bi_busy = a["blocks"]["texture"]["busy"].get<uint64_t>(),
                   tri_busy = b["blocks"]["texture"]["busy"].get<uint64_t>();
    EXPECT_GT(double(tri_busy), 1.5 * double(bi_busy))
        << "trilinear filters at half the bilinear rate";
}

TEST(Texture, CompressedTexturesMoveTheirCompressedBytes) {
    // The same draw reads each of a 64x64 texture's texels once, stored as
    // RGBA8 (16 KiB, 256 lines of 64 bytes), DXT1 (2 KiB, 32 lines) or DXT5
    // (4 KiB, 64 lines). The texture L1s hold and fetch the compressed
    // blocks, so every line of the texture is filled at least once into
    // some core's L1 and at most once into each, and the report's
    // texture_formats shows the bytes under the texture's format.
    const fs::path d = fs::path(::testing::TempDir()) / "gpusim_timing";
    fs::create_directories(d);
    struct Case {
        const char* name;
        uint32_t internal, block_bytes;
        uint64_t texture_bytes;
    };
    const Case cases[] = {{"RGBA8", 0, 0, 64 * 64 * 4},
                          {"BC1", 0x83F0 /* GL_COMPRESSED_RGB_S3TC_DXT1_EXT */, 8, 16 * 16 * 8},
                          {"BC3", 0x83F3 /* GL_COMPRESSED_RGBA_S3TC_DXT5_EXT */, 16, 16 * 16 * 16}};
    for (const Case& c : cases) {
        const std::string trace =
            (d / (std::string("texel-per-pixel-") + c.name + ".trace")).string();
        write_texel_per_pixel_scene(trace, c.internal, c.block_bytes);
        const auto r = run(trace, scratch(std::string("tpp-") + c.name), "--fidelity detailed");
        const uint64_t cores = std::stoull(r["config"]["gpu.cores"].get<std::string>());
        const auto& f = r["frames"][0]["timing"]["texture_formats"];
        ASSERT_EQ(f.size(), 1u) << c.name << ": one format sampled: " << f.dump();
        ASSERT_TRUE(f.contains(c.name)) << f.dump();
        const auto& s = f[c.name];
        // A texel a pixel, and the helper lanes' along the quad's diagonal:
        // what the functional texture unit read.
        EXPECT_EQ(s["texels"].get<uint64_t>(),
                  r["frames"][0]["counters"]["tex_nearest_texels"].get<uint64_t>());
        EXPECT_GE(s["texels"].get<uint64_t>(), 64u * 64u) << c.name << ": a texel a pixel";
        const uint64_t l2 = s["bytes_from_l2"].get<uint64_t>();
        EXPECT_GE(l2, c.texture_bytes) << c.name << ": every line reaches an L1";
        EXPECT_LE(l2, cores * c.texture_bytes) << c.name << ": at most once into each L1";
        EXPECT_GE(s["lines_requested"].get<uint64_t>(), c.texture_bytes / 64) << c.name;
    }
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
    for (const std::string args :
         {"", "-c tiny", "-c mobile", "-c desktop", "--fidelity detailed"}) {
        const fs::path out = scratch(t.name + "_preset");
        const auto r = run(trace, out, args);
        ASSERT_TRUE(r.contains("timing")) << args;
        size_t n = 0;
        for (const auto& e : fs::directory_iterator(base / "frames")) {
            EXPECT_EQ(slurp(e.path()), slurp(out / "frames" / e.path().filename()))
                << t.name << " " << e.path().filename() << " with '" << args << "'";
            ++n;
        }
        EXPECT_EQ(int(n), t.frames) << args;
    }
}

// --- Fidelity levels and sampling -------------------------------------------------

const std::vector<std::pair<std::string, std::string>> kLevels = {
    {"functional", "--fidelity functional"},
    {"approximate", "--fidelity approximate"},
    {"detailed", "--fidelity detailed"},
    {"adaptive", "--fidelity adaptive"},
    {"frames", "--fidelity detailed --sampling frames --sample-frames 2"},
    {"draws", "--fidelity detailed --sampling draws"},
};

TEST(Fidelity, EveryLevelDrawsTheSameFramesWithTheSameCounters) {
    for (const char* name :
         {"programs/es2gears.trace", "glmark2/texture-texture-filter_mipmap.trace",
          "glmark2/shadow.trace"}) {
        const std::string trace = (source_dir() / "traces" / name).string();
        std::map<std::string, nlohmann::json> reports;
        for (const auto& [level, args] : kLevels)
            reports[level] = run(trace, scratch(std::string("lvl_") + level), args);
        const nlohmann::json& f = reports["functional"];
        for (const auto& [level, args] : kLevels) {
            const nlohmann::json& r = reports[level];
            ASSERT_EQ(r["frames"].size(), f["frames"].size()) << level;
            EXPECT_EQ(r["totals"], f["totals"]) << name << " " << level;
            for (size_t i = 0; i < f["frames"].size(); ++i) {
                EXPECT_EQ(r["frames"][i]["counters"], f["frames"][i]["counters"])
                    << name << " " << level << " frame " << i;
                ASSERT_EQ(r["frames"][i]["draws"].size(), f["frames"][i]["draws"].size());
                for (size_t k = 0; k < f["frames"][i]["draws"].size(); ++k)
                    EXPECT_EQ(r["frames"][i]["draws"][k]["counters"],
                              f["frames"][i]["draws"][k]["counters"])
                        << level;
                const std::string png = app_frame(i);
                EXPECT_EQ(slurp(scratch_path(std::string("lvl_") + level) / "frames" / png),
                          slurp(scratch_path("lvl_functional") / "frames" / png))
                    << name << " " << level << " " << png;
            }
        }
    }
}

// Key paths of a JSON value: objects by key, arrays by their first element.
void keys(const nlohmann::json& j, const std::string& at, std::set<std::string>& out,
          const std::set<std::string>& optional) {
    if (j.is_object()) {
        for (const auto& [k, v] : j.items()) {
            if (optional.count(k)) continue;
            out.insert(at + "." + k);
            // Counter and statistic tables are keyed by name: their names are the schema's, not
            // their values.
            if (k == "statistics" || k == "statistic_definitions" || k == "config" ||
                k == "units" || k == "representative_of_frame" || k == "l1_bytes" ||
                k == "l2_bytes" || k == "dram_bytes" || k == "hit_rates")
                continue;
            keys(v, at + "." + k, out, optional);
        }
    } else if (j.is_array() && !j.empty()) {
        keys(j[0], at + "[]", out, optional);
    }
}

TEST(Fidelity, TheReportSchemaIsTheSameAtEveryLevel) {
    const std::string trace =
        (source_dir() / "traces/glmark2/texture-texture-filter_mipmap.trace").string();
    // Present only where they apply: the sampling method's own details, an
    // extrapolated figure's source, and the adaptive mode's choices.
    const std::set<std::string> optional = {
        "estimated_from_draw", "estimated_from_frame", "scale",           "detailed_frames",
        "estimated_error",     "error_basis",          "simulated_draws", "estimated_draws",
        "warmup_frames",       "unrendered_frames"};
    std::map<std::string, std::set<std::string>> schema;
    std::set<std::string> top;
    for (const auto& [level, args] : kLevels) {
        const nlohmann::json r = run(trace, scratch("schema_" + level), args);
        std::set<std::string> k;
        for (const auto& [key, v] : r.items()) k.insert(key);
        if (top.empty()) top = k;
        EXPECT_EQ(k, top) << level << ": the same top-level keys at every level";
        EXPECT_EQ(r["frames"][0].size(), 11u)
            << level
            << ": index, present_call, width, height, rendered, counters, draws, timing, level, "
               "queries, query_readbacks";
        if (level == "functional") {
            EXPECT_TRUE(r["timing"].is_null());
            EXPECT_TRUE(r["frames"][0]["timing"].is_null());
            continue;
        }
        keys(r["timing"], "timing", schema[level], optional);
        keys(r["frames"][1]["timing"], "frame", schema[level], optional);
    }
    for (const auto& [level, k] : schema)
        EXPECT_EQ(k, schema["detailed"]) << level << " against detailed";
}

TEST(Sampling, EveryFrameSelectedReproducesTheDetailedResult) {
    const std::string trace =
        (source_dir() / "traces/glmark2/shading-shading_phong.trace").string();
    const auto d = run(trace, scratch("all_detailed"), "--fidelity detailed");
    const auto s = run(trace, scratch("all_sampled"),
                       "--fidelity detailed --sampling frames --sample-frames 3");
    EXPECT_EQ(s["sampling"]["detailed_frames"], nlohmann::json::array({0, 1, 2}));
    EXPECT_EQ(s["timing"], d["timing"]);
    for (size_t i = 0; i < d["frames"].size(); ++i)
        EXPECT_EQ(s["frames"][i], d["frames"][i]) << "frame " << i;
}

TEST(Sampling, FrameSamplingExtrapolatesFromItsRepresentatives) {
    const std::string trace =
        (source_dir() / "traces/glmark2/shading-shading_phong.trace").string();
    const auto s = run(trace, scratch("two_sampled"),
                       "--fidelity detailed --sampling frames --sample-frames 2");
    const auto& rep = s["sampling"]["representative_of_frame"];
    ASSERT_EQ(rep.size(), 3u);
    EXPECT_EQ(rep[0], 0) << "the upload frame is unlike the others";
    EXPECT_EQ(rep[2], rep[1]) << "frames 1 and 2 draw the same";
    const size_t est = rep[1] == 1 ? 2 : 1;
    EXPECT_EQ(s["frames"][est]["level"], "estimated");
    EXPECT_EQ(s["frames"][est]["timing"]["core_cycles"],
              s["frames"][rep[1].get<size_t>()]["timing"]["core_cycles"]);
    uint64_t sum = 0;
    for (const auto& f : s["frames"]) sum += f["timing"]["core_cycles"].get<uint64_t>();
    EXPECT_NEAR(double(s["timing"]["core_cycles"].get<uint64_t>()), double(sum), 3.0)
        << "the total is the frames' sum";
}

// The frames run functionally leave the caches as they were, so a
// representative that ran cold would fetch far more from DRAM than it does in
// a detailed run; the frame before it runs in detail to warm them.
TEST(Sampling, RepresentativesRunWarm) {
    const fs::path dir = scratch("warm");
    const std::string trace = (dir / "bandwidth.trace").string();
    write_bandwidth_scene(trace, 12);
    // An L2 that holds the whole texture: a cold representative would fetch it again.
    const std::string l2 = " --set l2.size_kb=8192";
    const auto d = run(trace, scratch("warm_detailed"), "--fidelity detailed" + l2);
    const auto s = run(trace, scratch("warm_sampled"),
                       "--fidelity detailed --sampling frames --sample-frames 2" + l2);
    const auto& reps = s["sampling"]["detailed_frames"];
    ASSERT_EQ(reps.size(), 2u);
    const size_t r = reps[1].get<size_t>();
    ASSERT_GT(r, 1u) << "the steady frames' representative is a middle one";
    EXPECT_EQ(s["sampling"]["warmup_frames"], nlohmann::json::array({r - 1}));
    EXPECT_EQ(s["frames"][r - 1]["level"], "estimated");
    EXPECT_EQ(s["frames"][r - 1]["timing"]["estimated_from_frame"], r);
    const auto dram = [](const nlohmann::json& t) {
        uint64_t n = 0;
        for (const auto& [c, v] : t["bandwidth"]["dram_bytes"].items())
            n += v.value("read", uint64_t(0)) + v.value("write", uint64_t(0));
        return double(n);
    };
    const double want = dram(d["frames"][r]["timing"]), got = dram(s["frames"][r]["timing"]);
    // Warm, it reads a few lines at most; cold, it would read the 4 MiB texture again.
    EXPECT_NEAR(got, want, 1024.0) << "the representative's DRAM bytes as in the detailed run";
    EXPECT_NEAR(double(frame_cycles(s, r)) / double(frame_cycles(d, r)), 1.0, 0.02);
}

// Timing-only sampling: with no frame wanted, the frames frame sampling
// takes from a representative skip their pixel work, and every timing
// figure stays what the run that renders them reports.
TEST(Sampling, WithNoFrameWantedTheEstimatedFramesAreNotRendered) {
    const fs::path dir = scratch("timing_only");
    const std::string trace = (dir / "bandwidth.trace").string();
    write_bandwidth_scene(trace, 12);
    const std::string args = "--fidelity detailed --sampling frames --sample-frames 2";
    const auto full = run(trace, scratch("timing_only_full"), args);
    const fs::path out = scratch("timing_only_none");
    const auto none = run(trace, out, args + " --frames none");
    EXPECT_EQ(none["timing"], full["timing"]) << "the same figures without the pixel work";
    EXPECT_TRUE(fs::is_empty(out / "frames")) << "no frame written";
    std::set<size_t> timed;
    for (const auto& f : full["sampling"]["detailed_frames"]) timed.insert(f.get<size_t>());
    for (const auto& f : full["sampling"]["warmup_frames"]) timed.insert(f.get<size_t>());
    const auto& unrendered = none["sampling"]["unrendered_frames"];
    EXPECT_EQ(unrendered.size(), 12 - timed.size())
        << "every frame not timed: each clears what it draws";
    EXPECT_TRUE(full["sampling"]["unrendered_frames"].empty()) << "every frame wanted";
    ASSERT_EQ(none["frames"].size(), 12u);
    for (size_t i = 0; i < 12; ++i) {
        const auto& f = none["frames"][i];
        EXPECT_EQ(f["timing"], full["frames"][i]["timing"]) << "frame " << i;
        EXPECT_EQ(f["rendered"], timed.count(i) == 1) << "frame " << i;
        if (timed.count(i)) {
            EXPECT_EQ(f["counters"], full["frames"][i]["counters"]) << "frame " << i;
        } else {
            EXPECT_TRUE(f["counters"].is_null()) << "frame " << i << ": nothing counted";
            EXPECT_TRUE(f["draws"][0]["counters"].is_null()) << "frame " << i;
        }
    }
}

// The dependency check: a frame that draws a texture a later frame samples
// renders, though sampling takes its figures from a representative. Asked
// for one late frame only, the run renders the frames that frame needs.
TEST(Sampling, AFrameThatDrawsWhatALaterOneReadsIsRendered) {
    const fs::path dir = scratch("rtt");
    const std::string trace = (dir / "rtt.trace").string();
    write_render_to_texture_scene(trace, 12);
    const auto full = run(trace, scratch("rtt_full"), "--fidelity functional");
    const std::string args = "--fidelity detailed --sampling frames --sample-frames 2";
    const fs::path out = scratch("rtt_frame9");
    const auto r = run(trace, out, args + " --frames 9");
    std::set<size_t> timed;
    for (const auto& f : r["sampling"]["detailed_frames"]) timed.insert(f.get<size_t>());
    for (const auto& f : r["sampling"]["warmup_frames"]) timed.insert(f.get<size_t>());
    ASSERT_EQ(timed.count(1), 0u) << "frame 1 is not simulated, so only the check renders it";
    ASSERT_EQ(timed.count(9), 0u);
    std::set<size_t> unrendered;
    for (const auto& f : r["sampling"]["unrendered_frames"]) unrendered.insert(f.get<size_t>());
    EXPECT_EQ(unrendered.count(1), 0u) << "frame 1 draws the texture frame 9 shows";
    EXPECT_EQ(unrendered.count(9), 0u) << "frame 9 is wanted";
    for (size_t f = 2; f < 9; ++f)
        EXPECT_EQ(unrendered.count(f), timed.count(f) ? 0u : 1u) << "frame " << f;
    // The report holds the frames asked for.
    ASSERT_EQ(r["frames"].size(), 1u);
    EXPECT_EQ(r["frames"][0]["index"], 9);
    EXPECT_EQ(r["frames"][0]["rendered"], true);
    EXPECT_EQ(r["frames"][0]["counters"], full["frames"][9]["counters"]);
    EXPECT_EQ(slurp(out / "frames" / app_frame(9)),
              slurp(scratch_path("rtt_full") / "frames" / app_frame(9)))
        << "frame 9 shows what frame 1 drew";
    const func::Image img = func::read_png((out / "frames" / app_frame(9)).string());
    EXPECT_GT(int(img.rgb[3 * (32 * img.width + 48) + 1]), 100)
        << "the pattern (not the black of an undrawn texture)";
}

TEST(Sampling, DrawSamplingSimulatesOneDrawPerCluster) {
    const std::string trace =
        (source_dir() / "traces/glmark2/shading-shading_phong.trace").string();
    const auto s = run(trace, scratch("draw_sampled"), "--fidelity detailed --sampling draws");
    EXPECT_EQ(s["sampling"]["simulated_draws"], 1) << "the same draw in each of three frames";
    EXPECT_EQ(s["sampling"]["estimated_draws"], 2);
    EXPECT_EQ(s["frames"][1]["draws"][0]["level"], "estimated");
    EXPECT_EQ(s["frames"][1]["draws"][0]["timing"]["estimated_from_draw"], 0);
}

// --- Query objects -------------------------------------------------------------

// The scene traces/scenes/queries.cpp: per frame after the first, a heavy
// full-window quad timed by GL_TIME_ELAPSED, an occluder, a quad wholly
// behind it (GL_ANY_SAMPLES_PASSED), one half behind it, a small quad timed
// too, and a fan of 24 triangles (GL_PRIMITIVES_GENERATED), between two
// GL_TIMESTAMP counters; every result read back, with llvmpipe's value.
TEST(Queries, OcclusionAndPrimitiveCountsAreLlvmpipesAndTimersAreSimulatedTime) {
    const std::string trace = (source_dir() / "traces/scenes/queries.trace").string();
    for (const char* level : {"approximate", "functional"}) {
        const auto r = run(trace, scratch(std::string("queries_") + level),
                           std::string("--fidelity ") + level);
        const bool timed = std::string(level) != "functional";
        ASSERT_EQ(r["frames"].size(), 4u);
        uint64_t last_timestamp = 0;
        for (size_t f = 1; f < 4; ++f) {
            const auto& fr = r["frames"][f];
            std::map<uint64_t, nlohmann::json> by_number;
            std::vector<nlohmann::json> elapsed, stamps;
            for (const auto& q : fr["queries"]) {
                by_number[q["number"].get<uint64_t>()] = q;
                if (q["target"] == "GL_TIME_ELAPSED") elapsed.push_back(q);
                if (q["target"] == "GL_TIMESTAMP") stamps.push_back(q);
            }
            ASSERT_EQ(by_number.size(), 8u) << level << " frame " << f;
            ASSERT_EQ(fr["query_readbacks"].size(), 8u);
            // GL 4.6 §17.3.5 and the primitive queries: counts of what the
            // model drew, equal to what llvmpipe answered the program.
            size_t counted = 0;
            for (const auto& b : fr["query_readbacks"]) {
                ASSERT_FALSE(b["query"].is_null());
                const auto& q = by_number.at(b["query"].get<uint64_t>());
                if (q["target"] == "GL_TIME_ELAPSED" || q["target"] == "GL_TIMESTAMP") continue;
                EXPECT_EQ(q["result"], b["captured"]) << level << " frame " << f << " " << q;
                ++counted;
            }
            EXPECT_EQ(counted, 4u);
            ASSERT_EQ(elapsed.size(), 2u);
            ASSERT_EQ(stamps.size(), 2u);
            if (!timed) {
                for (const auto& q : elapsed) EXPECT_TRUE(q["result"].is_null()) << q;
                for (const auto& q : stamps) EXPECT_TRUE(q["result"].is_null()) << q;
                continue;
            }
            // Timers are simulated nanoseconds (GL 4.6 §4.3): each starts
            // once the commands before it are done and stops once the draw
            // it brackets has retired, so it holds at least that draw's own
            // time; the counters bracket both, inside the frame.
            const double ns_per_cycle =
                fr["timing"]["time_ns"].get<double>() / fr["timing"]["core_cycles"].get<double>();
            const auto& draws = fr["draws"];
            const uint64_t heavy = elapsed[0]["result"], light = elapsed[1]["result"];
            const double heavy_own = draws[0]["timing"]["own_core_cycles"].get<double>(),
                         light_own = draws[4]["timing"]["own_core_cycles"].get<double>();
            EXPECT_GE(double(heavy), heavy_own * ns_per_cycle - 1.0) << "frame " << f;
            EXPECT_GE(double(light), light_own * ns_per_cycle - 1.0) << "frame " << f;
            EXPECT_GT(heavy, 100 * light) << "48 loop iterations on every pixel against a few";
            const uint64_t t0 = stamps[0]["result"], t1 = stamps[1]["result"];
            EXPECT_GE(t0, last_timestamp) << "time runs on across frames";
            EXPECT_GE(t1 - t0, heavy + light);
            EXPECT_LE(double(t1 - t0), fr["timing"]["time_ns"].get<double>());
            last_timestamp = t1;
        }
    }
}

TEST(Queries, AFrameThatSamplingLeavesOutHasCountsButNoTimes) {
    const std::string trace = (source_dir() / "traces/scenes/queries.trace").string();
    const auto r = run(trace, scratch("queries_sampled"),
                       "--fidelity detailed --sampling frames --sample-frames 2");
    size_t estimated = 0;
    for (size_t f = 1; f < r["frames"].size(); ++f) {
        const auto& fr = r["frames"][f];
        // Warm-up frames run on the timing model (to warm its caches) and
        // report their representative's figures; the others run functionally.
        const auto& warm = r["sampling"]["warmup_frames"];
        const bool skipped = fr["level"] == "estimated" &&
                             std::find(warm.begin(), warm.end(), nlohmann::json(f)) == warm.end();
        estimated += skipped;
        for (const auto& q : fr["queries"]) {
            if (q["target"] == "GL_TIME_ELAPSED" || q["target"] == "GL_TIMESTAMP")
                EXPECT_EQ(q["result"].is_null(), skipped) << "frame " << f << " " << q;
            else
                EXPECT_FALSE(q["result"].is_null());
        }
    }
    EXPECT_GE(estimated, 1u);
}

TEST(Queries, AFrameTimingOnlySamplingLeavesUnrenderedHasNoCounts) {
    const std::string trace = (source_dir() / "traces/scenes/queries.trace").string();
    const std::string args = "--fidelity detailed --sampling frames --sample-frames 2";
    const auto full = run(trace, scratch("queries_full"), args);
    const auto r = run(trace, scratch("queries_timing_only"), args + " --frames none");
    EXPECT_EQ(r["timing"], full["timing"]);
    const auto& unrendered = r["sampling"]["unrendered_frames"];
    ASSERT_FALSE(unrendered.empty()) << "a frame with queries need not render";
    for (size_t f = 0; f < r["frames"].size(); ++f) {
        const bool drawn = r["frames"][f]["rendered"].get<bool>();
        EXPECT_EQ(drawn, std::find(unrendered.begin(), unrendered.end(), nlohmann::json(f)) ==
                             unrendered.end());
        const auto& qs = r["frames"][f]["queries"];
        ASSERT_EQ(qs.size(), full["frames"][f]["queries"].size());
        for (size_t i = 0; i < qs.size(); ++i) {
            if (qs[i]["target"] == "GL_TIME_ELAPSED" || qs[i]["target"] == "GL_TIMESTAMP")
                EXPECT_EQ(qs[i]["result"], full["frames"][f]["queries"][i]["result"]);
            else if (drawn)
                EXPECT_EQ(qs[i]["result"], full["frames"][f]["queries"][i]["result"]);
            else
                EXPECT_TRUE(qs[i]["result"].is_null()) << "frame " << f << ": nothing counted";
        }
    }
}

// A draw that runs at the other DRAM model than the draws in flight does not
// wait for them: the GPU would not drain its pipe for it. glxgears' first
// frame switches between the models from draw to draw; when a switch waited,
// that frame took 30% more cycles at adaptive than at detailed.
TEST(Adaptive, SwitchingTheDramModelDoesNotDrainThePipe) {
    const std::string trace = (source_dir() / "traces/programs/glxgears.trace").string();
    const auto d = run(trace, scratch("switch_detailed"), "--fidelity detailed");
    const auto a = run(trace, scratch("switch_adaptive"), "--fidelity adaptive");
    ASSERT_EQ(a["frames"][0]["level"], "mixed") << "the frame this test is about switches";
    for (size_t f = 0; f < d["frames"].size(); ++f)
        EXPECT_NEAR(double(frame_cycles(a, f)) / double(frame_cycles(d, f)), 1.0, 0.03)
            << "frame " << f;
}

TEST(Adaptive, SwitchesToDetailedWhereTheIndicatorsSaySo) {
    const fs::path d = scratch("adaptive_scenes");
    const std::string contention = (d / "contention.trace").string(),
                      shader = (d / "shader.trace").string();
    write_contention_scene(contention);
    write_shader_scene(shader, 3);
    auto levels = [](const nlohmann::json& r) {
        std::vector<std::string> v;
        for (const auto& c : r["adaptive"]) v.push_back(c["level"]);
        return v;
    };
    // Random texels from every pixel: DRAM row conflicts and L2 MSHRs full,
    // so after the first (detailed, to learn) every draw stays detailed.
    const auto c = run(contention, scratch("adaptive_contention"), "--fidelity adaptive");
    EXPECT_EQ(levels(c), (std::vector<std::string>{"detailed", "detailed", "detailed"}));
    EXPECT_NE(c["adaptive"][1]["reason"].get<std::string>().find("over the thresholds"),
              std::string::npos);
    // Arithmetic only: approximate after the first.
    const auto s = run(shader, scratch("adaptive_shader"), "--fidelity adaptive");
    EXPECT_EQ(levels(s), (std::vector<std::string>{"detailed", "approximate", "approximate"}));
    EXPECT_NE(s["adaptive"][1]["reason"].get<std::string>().find("under the thresholds"),
              std::string::npos);
    EXPECT_EQ(s["frames"][1]["level"], "approximate");
}

// ---- draws in flight together (cp.draws_in_flight) ------------------------

std::string in_flight(int n) {
    return "--set cp.draws_in_flight=" + std::to_string(n);
}

std::string interlock_trace() {
    const fs::path d = fs::path(::testing::TempDir()) / "gpusim_timing";
    fs::create_directories(d);
    const std::string trace = (d / "interlock.trace").string();
    write_interlock_scene(trace);
    return trace;
}

// Overlapping draws changes when work happens, never what is drawn: the
// same frames and functional counters at 1, 2 and 7 draws in flight, on a
// render-to-texture chain, a tessellated scene, a geometry shader, many
// small draws and the depth-interlock scene.
TEST(Overlap, FramesAndCountersAreTheSameAtEveryDrawsInFlight) {
    const fs::path d = fs::path(::testing::TempDir()) / "gpusim_timing";
    fs::create_directories(d);
    const std::string geometry = (d / "overlap_geometry.trace").string();
    write_geometry_scene(geometry);
    const std::vector<std::string> traces = {
        (source_dir() / "traces/scenes/postprocess.trace").string(),
        (source_dir() / "traces/scenes/tessellation-pn.trace").string(),
        (source_dir() / "traces/glmark2/ideas-speed_duration.trace").string(), geometry,
        interlock_trace()};
    for (const auto& trace : traces) {
        const std::string stem = fs::path(trace).stem().string();
        const fs::path one = scratch("overlap_1_" + stem);
        const auto r1 = run(trace, one, in_flight(1));
        ASSERT_FALSE(r1.is_null()) << trace;
        for (int n : {2, 7}) {
            const fs::path out = scratch("overlap_" + std::to_string(n) + "_" + stem);
            const auto rn = run(trace, out, in_flight(n));
            ASSERT_FALSE(rn.is_null()) << trace;
            EXPECT_EQ(r1.at("totals"), rn.at("totals")) << trace << " at " << n;
            ASSERT_EQ(r1.at("frames").size(), rn.at("frames").size());
            for (size_t f = 0; f < r1.at("frames").size(); ++f) {
                EXPECT_EQ(r1["frames"][f]["counters"], rn["frames"][f]["counters"]) << trace;
                EXPECT_EQ(slurp(one / "frames" / app_frame(f)),
                          slurp(out / "frames" / app_frame(f)))
                    << trace << " frame " << f << " at " << n << " draws in flight";
            }
        }
    }
}

uint64_t draw_field(const nlohmann::json& d, const char* f) {
    return d.at("timing").at(f).get<uint64_t>();
}

// glmark2's ideas scene draws 180 small meshes a frame, each a few hundred
// cycles: with one draw in the pipe each pays the pipeline's fill and
// drain. Four in flight hide most of it.
TEST(Overlap, AFrameOfManySmallIndependentDrawsGetsFaster) {
    const std::string trace = (source_dir() / "traces/glmark2/ideas-speed_duration.trace").string();
    const auto r1 = run(trace, scratch("small_1"), in_flight(1));
    const auto r4 = run(trace, scratch("small_4"), in_flight(4));
    ASSERT_FALSE(r1.is_null());
    ASSERT_FALSE(r4.is_null());
    const auto& f1 = r1.at("frames").at(1);
    const auto& f4 = r4.at("frames").at(1);
    ASSERT_GT(f1.at("draws").size(), 100u);
    EXPECT_LT(double(frame_cycles(r4, 1)), 0.6 * double(frame_cycles(r1, 1)));
    // At 1 a draw's span is the time it added; at 4 spans overlap, the
    // time each added sums to no more than the frame, and each block's
    // busy cycles, charged draw by draw, sum to the frame's.
    uint64_t span = 0, own = 0;
    for (const auto& dr : f1.at("draws"))
        EXPECT_EQ(draw_field(dr, "core_cycles"), draw_field(dr, "own_core_cycles"));
    for (const auto& dr : f4.at("draws")) {
        span += draw_field(dr, "core_cycles");
        own += draw_field(dr, "own_core_cycles");
        EXPECT_LE(draw_field(dr, "own_core_cycles"), draw_field(dr, "core_cycles"));
    }
    EXPECT_GT(span, frame_cycles(r4, 1));
    EXPECT_LE(own, frame_cycles(r4, 1));
    for (const char* b : {"raster", "rop", "vertex_fetch", "clip"}) {
        uint64_t busy = 0;
        for (const auto& dr : f4.at("draws"))
            busy += dr.at("timing").at("blocks").at(b).at("busy").get<uint64_t>();
        EXPECT_EQ(busy, f4.at("timing").at("blocks").at(b).at("busy").get<uint64_t>()) << b;
    }
}

// GL 4.6 §2.1: commands are processed in the order received, and each
// takes effect before the next. The post-processing passes each sample the
// target the pass before wrote, so none may start before that pass has
// left the pipe (its span is then all its own); the interlock scene's
// second draw tests early against depth the first writes late, so its
// early tests wait (clip's interlock stall) and fail where the first drew,
// as in order: red odd columns and green even ones in the bottom half.
TEST(Overlap, DrawsThatDependOnEachOtherAreNotReordered) {
    const auto pp = run((source_dir() / "traces/scenes/postprocess.trace").string(),
                        scratch("dep_pp"), in_flight(4));
    ASSERT_FALSE(pp.is_null());
    size_t passes = 0;
    for (const auto& dr : pp.at("frames").at(1).at("draws"))
        if (dr.at("program").get<uint32_t>() != 1) {
            ++passes;
            EXPECT_EQ(draw_field(dr, "core_cycles"), draw_field(dr, "own_core_cycles"))
                << "pass at call " << dr.at("call");
        }
    EXPECT_EQ(passes, 4u);

    const std::string trace = interlock_trace();
    const fs::path o1 = scratch("dep_interlock_1"), o4 = scratch("dep_interlock_4");
    const auto r1 = run(trace, o1, in_flight(1));
    const auto r4 = run(trace, o4, in_flight(4));
    ASSERT_FALSE(r1.is_null());
    ASSERT_FALSE(r4.is_null());
    auto interlock = [](const nlohmann::json& r) {
        return r.at("timing").at("blocks").at("clip").at("stall").at("interlock").get<uint64_t>();
    };
    EXPECT_EQ(interlock(r1), 0u);
    EXPECT_GT(interlock(r4), 0u);
    const func::Image img = func::read_png((o4 / "frames" / app_frame(1)).string());
    ASSERT_EQ(img.width, 128u);
    for (uint32_t y = 64; y < 128; ++y)  // rows top to bottom: the bottom half
        for (uint32_t x = 0; x < 128; ++x) {
            const uint8_t* p = &img.rgb[(size_t(y) * img.width + x) * 3];
            const bool red = x % 2 == 1;
            ASSERT_TRUE(p[0] == (red ? 255 : 0) && p[1] == (red ? 0 : 255) && p[2] == 0)
                << "pixel " << x << "," << y;
        }
    const uint8_t* top = &img.rgb[(size_t(10) * img.width + 10) * 3];
    EXPECT_EQ(top[2], 255) << "the tiles draw over the top half";
    EXPECT_LT(frame_cycles(r4, 1), frame_cycles(r1, 1));
}

// Every figure is a count of something the model did: a depth-only pass
// (colour writes masked off, GL 4.6 §17.4.2.2) writes no colour, so the ROP
// charges no colour writes and the colour cache sees no traffic; each
// fragment warp costs the ROP its one cycle.
TEST(Rop, ADepthOnlyPassChargesNoColourWrites) {
    const auto r = run((source_dir() / "traces/microbench/microbench-depth.trace").string(),
                       scratch("depth_only"), "");
    ASSERT_FALSE(r.is_null());
    const auto& f = r.at("frames").at(1);
    EXPECT_EQ(f.at("counters").at("pixels_written").get<uint64_t>(), 0u);
    EXPECT_GT(f.at("counters").at("early_z_tests").get<uint64_t>(), 60000u);
    const auto& st = f.at("timing").at("statistics");
    EXPECT_FALSE(st.contains("rop.pixels_written"));
    for (const auto& [k, v] : st.items()) EXPECT_NE(k.rfind("color_cache.", 0), 0u) << k;
    EXPECT_EQ(st.at("rop.busy").get<uint64_t>(), f.at("counters").at("ps_warps").get<uint64_t>());
}

INSTANTIATE_TEST_SUITE_P(Committed, PresetFrames, ::testing::ValuesIn(committed_traces()),
                         [](const auto& info) { return test_name(info.param.name); });

}  // namespace
}  // namespace gpusim::test
