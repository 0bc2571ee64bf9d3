// The middle tier: each block of the timing model built alone, against stub
// neighbours, with its simulated timing asserted against its parameters:
// a cache's hit and miss latency, its lookup ports and MSHRs; the
// rasterizer's quads and triangles per clock; a shader core's issue rate
// under its ALU lanes; the tessellator's domain points per clock.

#include <GLES3/gl32.h>

#include <chrono>
#include <functional>
#include <thread>

#include "gpu/cache/cache_module.hpp"
#include "gpu/geometry/geometry.hpp"
#include "gpu/raster/rasterizer.hpp"
#include "gpu/shader_core/shader_core.hpp"
#include "gpu/tessellator/tessellator.hpp"
#include "support/gl_scene.hpp"
#include "tests/gpu/block_harness.hpp"

namespace gpusim::test {
namespace {

using gpu::Client;
using gpu::kNeverTick;

gpu::CacheParams small_cache(uint32_t latency, uint32_t ports, uint32_t mshrs) {
    gpu::CacheParams p;
    p.geometry = {16384, 4, 64, mem::Replacement::LRU};
    p.latency = latency;
    p.ports = ports;
    p.mshrs = mshrs;
    p.owner = Client::Other;
    return p;
}

gpu::MemRequest read(uint64_t line, gpu::MemSink* sink, uint64_t tag) {
    return {line, false, false, Client::Texture, 0xff, sink, tag};
}

TEST(CacheBlock, AMissPaysTheLevelBelowAndAFillCycleAHitOnlyItsLatency) {
    Bench b;
    gpu::CacheModule cache("cache", b.ctx, b.ctx.core, small_cache(30, 2, 4));
    StubMemory below(b.ctx, 100);
    cache.below(below);
    Responses r;
    gpu::Tick miss = 0, hit = 0;
    Script s("script", b.ctx, [&] {
        miss = cache.request(read(5, &r, 1), b.at(0));
        gpu::wait_until(b.at(200));
        hit = cache.request(read(5, &r, 2), b.at(200));
    });
    b.run();
    EXPECT_EQ(miss, kNeverTick) << "a miss is answered later, through the sink";
    // The level below is asked once the tags have been read (the hit
    // latency), answers 100 cycles later, and the fill takes one more.
    ASSERT_EQ(below.asked.size(), 1u);
    EXPECT_EQ(below.asked[0].at, b.at(30));
    ASSERT_EQ(r.got.size(), 1u);
    EXPECT_EQ(r.got[0], std::make_pair(uint64_t(1), b.at(131)));
    EXPECT_EQ(hit, b.at(230)) << "a hit is known at once: its lookup plus the hit latency";
    const gpu::CacheClientStats& st = cache.stats().client[size_t(Client::Texture)];
    EXPECT_EQ(st.lookups.value(), 2u);
    EXPECT_EQ(st.hits.value(), 1u);
    EXPECT_EQ(st.misses.value(), 1u);
    EXPECT_EQ(st.fill_bytes.value(), 64u);
}

TEST(CacheBlock, ItsPortsTakeSoManyLookupsACycleAndNoMore) {
    Bench b;
    gpu::CacheModule cache("cache", b.ctx, b.ctx.core, small_cache(30, 2, 4));
    StubMemory below(b.ctx, 100);
    cache.below(below);
    std::vector<gpu::Tick> done;
    Script s("script", b.ctx, [&] {
        // Whole-line writes allocate without a fetch: answered at their hit time.
        for (uint64_t line = 10; line < 15; ++line)
            done.push_back(cache.request({line, true, true, Client::Color}, b.at(0)));
    });
    b.run();
    // Two lookups in cycle 0, two in cycle 1, the fifth in cycle 2.
    EXPECT_EQ(done, (std::vector<gpu::Tick>{b.at(30), b.at(30), b.at(31), b.at(31), b.at(32)}));
    EXPECT_TRUE(below.asked.empty());
    EXPECT_EQ(cache.stats().time.busy().value(), 2u) << "two cycles with every port taken";
}

TEST(CacheBlock, MissesToOneLineMergeIntoOneFill) {
    Bench b;
    gpu::CacheModule cache("cache", b.ctx, b.ctx.core, small_cache(30, 2, 4));
    StubMemory below(b.ctx, 100);
    cache.below(below);
    Responses r;
    Script s("script", b.ctx, [&] {
        cache.request(read(7, &r, 1), b.at(0));
        cache.request(read(7, &r, 2), b.at(3));
    });
    b.run();
    EXPECT_EQ(below.asked.size(), 1u);
    ASSERT_EQ(r.got.size(), 2u);
    EXPECT_EQ(r.got[0].second, b.at(131));
    EXPECT_EQ(r.got[1].second, b.at(131)) << "the merged miss is answered with the fill";
    EXPECT_EQ(cache.stats().client[size_t(Client::Texture)].mshr_merges.value(), 1u);
}

TEST(CacheBlock, AMissWaitsForAFreeMshrAndCountsTheWait) {
    Bench b;
    gpu::CacheModule cache("cache", b.ctx, b.ctx.core, small_cache(30, 2, 1));
    StubMemory below(b.ctx, 100);
    cache.below(below);
    Responses r;
    Script s("script", b.ctx, [&] {
        cache.request(read(1, &r, 1), b.at(0));
        cache.request(read(2, &r, 2), b.at(0));
    });
    b.run();
    // The second miss finds the one MSHR busy until the first line arrives
    // from below (cycle 130), then looks up again and goes below 30 cycles
    // later; it waited 130 cycles for the MSHR.
    ASSERT_EQ(below.asked.size(), 2u);
    EXPECT_EQ(below.asked[1].at, b.at(160));
    ASSERT_EQ(r.got.size(), 2u);
    EXPECT_EQ(r.got[0], std::make_pair(uint64_t(1), b.at(131)));
    EXPECT_EQ(r.got[1], std::make_pair(uint64_t(2), b.at(261)));
    EXPECT_EQ(cache.stats().time.stall(gpu::CacheStall::MshrFull).value(), 130u);
}

// A draw that reaches the functional GPU's state without running, for the
// blocks to run: `count` vertices of `mode` with a program of `stages`.
struct HeldDraw {
    GlScene scene{64, 64};
    std::unique_ptr<func::DrawRun> run;
    gpu::DrawState state;
    // `setup`: more state for the draw (blending, tests), set after the program.
    HeldDraw(const std::vector<std::pair<uint32_t, std::string>>& stages, uint32_t mode, int count,
             int patch_vertices = 0, const std::function<void(GlScene&)>& setup = {}) {
        scene.program(stages, {{"p", 0}});
        if (setup) setup(scene);
        std::vector<float> pos;
        for (int i = 0; i < count; ++i)
            pos.insert(pos.end(), {float(i % 7) / 7.0f - 0.5f, float(i % 5) / 5.0f - 0.5f, 0, 1});
        scene.attrib(0, 4, pos);
        if (patch_vertices)
            scene.call("glPatchParameteri",
                       {Calls::u(GL_PATCH_VERTICES), Calls::i(patch_vertices)});
        scene.hold_draws();
        scene.draw_arrays(mode, 0, count);
        start();
    }
    // A fresh run of the held draw (one per simulation).
    void start() {
        run.reset();
        run = std::make_unique<func::DrawRun>(scene.gpu(), scene.held().at(0));
        state.run = run.get();
        state.index = 0;
        state.tessellated = run->tessellated();
        state.geometry = run->has_geometry();
    }
};

const std::string kVs = "attribute vec4 p; void main() { gl_Position = p; }";
const std::string kFs = "precision mediump float; void main() { gl_FragColor = vec4(1.0); }";

// Primitives as primitive assembly would describe them.
gpu::PrimWork prim(gpu::DrawState* d, uint32_t triangles, uint32_t quads, uint32_t early = 0) {
    gpu::PrimWork w;
    w.draw = d;
    w.triangles = triangles;
    w.quads = quads;
    w.early_tests = early;
    return w;
}

struct RasterRun {
    std::vector<gpu::Tick> rasterized;
    uint64_t busy = 0;
};

RasterRun run_rasterizer(const gpu::RasterizerParams& p, HeldDraw& d,
                         const std::vector<gpu::PrimWork>& prims) {
    Bench b;
    gpu::Rasterizer rs("raster", b.ctx, p);
    sc_core::sc_fifo<gpu::PrimWork> in("in", 16);
    sc_core::sc_fifo<gpu::WarpJob> cores("cores", 16);
    StubMemory depth(b.ctx, 10);
    ProgressLog log;
    rs.in(in);
    rs.to_cores(cores);
    rs.depth(depth);
    rs.progress.bind(log);
    Script s("primitive_assembly", b.ctx, [&] {
        for (const auto& w : prims) in.write(w);
        gpu::PrimWork end;
        end.end = true;
        end.draw = &d.state;
        in.write(end);
    });
    b.run();
    RasterRun out;
    for (const auto& e : log.got)
        if (e.p.kind == gpu::DrawProgress::Rasterized) out.rasterized.push_back(e.at);
    out.busy = rs.time().busy().value();
    return out;
}

TEST(RasterizerBlock, TraversesQuadsPerClock) {
    HeldDraw d({{GL_VERTEX_SHADER, kVs}, {GL_FRAGMENT_SHADER, kFs}}, GL_TRIANGLES, 3);
    gpu::RasterizerParams p;
    p.quads_per_clock = 4;
    const RasterRun r = run_rasterizer(
        p, d, {prim(&d.state, 1, 400), prim(&d.state, 1, 400), prim(&d.state, 1, 6)});
    // 400 quads at 4 a clock are 100 cycles; 6 quads take 2.
    EXPECT_EQ(r.busy, 202u);
    ASSERT_EQ(r.rasterized.size(), 1u);
    EXPECT_EQ(r.rasterized[0], gpu::Tick(202) * 1000000) << "the draw's last warp is out at 202";
}

TEST(RasterizerBlock, TheSlowestOfSetupTraversalAndEarlyZSetsThePace) {
    HeldDraw d({{GL_VERTEX_SHADER, kVs}, {GL_FRAGMENT_SHADER, kFs}}, GL_TRIANGLES, 3);
    gpu::RasterizerParams p;
    p.triangles_per_clock = 0.5;
    p.quads_per_clock = 4;
    p.early_z_quads_per_clock = 2;
    // Setup: 100 triangles at 0.5 a clock, 200 cycles (traversal 100).
    EXPECT_EQ(run_rasterizer(p, d, {prim(&d.state, 100, 400)}).busy, 200u);
    // Early Z: 1600 tested pixels are 400 quads, at 2 a clock 200 cycles (traversal 25).
    d.start();
    EXPECT_EQ(run_rasterizer(p, d, {prim(&d.state, 1, 100, 1600)}).busy, 200u);
}

struct CoreRun {
    uint64_t alu = 0, cycles = 0;
};

// Every vertex batch of the draw through one core; the cycle the last leaves.
CoreRun run_core(const gpu::ShaderCoreParams& p, HeldDraw& d) {
    Bench b;
    gpu::ShaderCore core("core0", b.ctx, p, gpu::TextureUnitParams{}, false);
    sc_core::sc_fifo<gpu::WarpJob> in("in", 16);
    sc_core::sc_fifo<gpu::FragmentDone> rop("rop", 16);
    StubMemory l2(b.ctx, 10);
    ProgressLog log;
    core.in(in);
    core.to_rop(rop);
    core.memory(l2);
    core.progress.bind(log);
    const size_t batches = d.run->vertex_batches().size();
    Script s("vertex_fetch", b.ctx, [&] {
        for (size_t k = 0; k < batches; ++k) in.write({gpu::WarpJob::Vertex, &d.state, k, nullptr});
    });
    log.also = [&](const gpu::DrawProgress&) {
        if (log.got.size() == batches) sc_core::sc_stop();
    };
    b.run();
    EXPECT_EQ(log.got.size(), batches);
    CoreRun out;
    out.alu = core.stats().instructions[size_t(isa::OpClass::Alu)].value();
    out.cycles = b.cycle(log.got.back().at);
    return out;
}

TEST(ShaderCoreBlock, IssuesNoFasterThanItsAluLanesAllow) {
    // Straight-line ALU work, four independent chains (the components) per lane.
    std::string vs = "attribute vec4 p; void main() { vec4 a = p;";
    for (int i = 0; i < 24; ++i) vs += " a = a * 1.0625 + vec4(0.25, 0.5, 0.75, 1.0);";
    vs += " gl_Position = a; }";
    HeldDraw d({{GL_VERTEX_SHADER, vs}, {GL_FRAGMENT_SHADER, kFs}}, GL_POINTS, 32 * 8);
    ASSERT_GE(d.run->vertex_batches().size(), 8u);
    gpu::ShaderCoreParams p;  // 32-wide warps, 32 slots, one issue a cycle
    p.alu_lanes = 32;
    const CoreRun wide = run_core(p, d);
    d.start();
    p.alu_lanes = 8;  // a warp instruction occupies the ALU for 32 / 8 = 4 cycles
    const CoreRun narrow = run_core(p, d);
    EXPECT_EQ(wide.alu, narrow.alu) << "the same instructions";
    ASSERT_GT(narrow.alu, 8u * 24 * 4) << "at least the shader's multiply-adds, per warp";
    EXPECT_GE(narrow.cycles, 4 * narrow.alu) << "one ALU instruction per 4 cycles at most";
    // With eight warps to interleave, the narrow ALU is the limit throughout.
    EXPECT_LT(double(narrow.cycles), 1.1 * 4.0 * double(narrow.alu));
    EXPECT_LT(wide.cycles, narrow.cycles / 2);
}

TEST(TessellatorBlock, GeneratesDomainPointsPerClock) {
    const std::string vs = "#version 320 es\nin vec4 p; void main() { gl_Position = p; }";
    const std::string tcs =
        "#version 320 es\nlayout(vertices = 4) out;\n"
        "void main() {\n"
        "  gl_out[gl_InvocationID].gl_Position = gl_in[gl_InvocationID].gl_Position;\n"
        "  gl_TessLevelInner[0] = 7.0; gl_TessLevelInner[1] = 7.0;\n"
        "  for (int i = 0; i < 4; ++i) gl_TessLevelOuter[i] = 7.0;\n"
        "}\n";
    const std::string tes =
        "#version 320 es\nlayout(quads, equal_spacing, ccw) in;\n"
        "void main() {\n"
        "  vec4 a = mix(gl_in[0].gl_Position, gl_in[1].gl_Position, gl_TessCoord.x);\n"
        "  vec4 b = mix(gl_in[3].gl_Position, gl_in[2].gl_Position, gl_TessCoord.x);\n"
        "  gl_Position = mix(a, b, gl_TessCoord.y);\n"
        "}\n";
    const std::string fs =
        "#version 320 es\nprecision mediump float; out vec4 c; void main() { c = vec4(1.0); }";
    const int patches = 6;
    HeldDraw d({{GL_VERTEX_SHADER, vs},
                {GL_TESS_CONTROL_SHADER, tcs},
                {GL_TESS_EVALUATION_SHADER, tes},
                {GL_FRAGMENT_SHADER, fs}},
               GL_PATCHES, 4 * patches, 4);
    ASSERT_TRUE(d.state.tessellated);

    Bench b;
    gpu::TessellatorParams p;
    p.points_per_clock = 1.0;
    p.primitives_per_clock = 4.0;
    p.output_buffer = 65536;  // primitive assembly never holds it back here
    gpu::Tessellator ts("tessellator", b.ctx, p);
    sc_core::sc_fifo<gpu::DrawJob> in("in", 2);
    sc_core::sc_fifo<gpu::WarpJob> cores("cores", 16);
    ProgressLog log;
    ts.in(in);
    ts.to_cores(cores);
    ts.progress.bind(log);
    func::DrawRun& run = *d.run;
    // The vertices are shaded before the draw starts; a stub core shades
    // each control warp at once and tells the tessellator.
    Script vertex("vertices", b.ctx, [&] {
        for (size_t k = 0; k < run.vertex_batches().size(); ++k) {
            run.shade_vertices(k, nullptr);
            ts.write({gpu::DrawProgress::VertexBatchShaded, &d.state, k});
        }
        in.write({&d.state});
    });
    Script core("core", b.ctx, [&] {
        for (;;) {
            const gpu::WarpJob j = cores.read();
            if (j.kind != gpu::WarpJob::Control) continue;
            run.shade_control(j.batch, nullptr);
            ts.write({gpu::DrawProgress::ControlWarpShaded, &d.state, j.batch});
        }
    });
    log.also = [&](const gpu::DrawProgress& m) {
        if (m.kind == gpu::DrawProgress::TessellationDone) sc_core::sc_stop();
    };
    b.run();
    // GL 4.6 §11.2.2.2: a quad at equal spacing 7 has 8 x 8 domain points
    // and 7 x 7 x 2 triangles; 64 points at 1 a clock outlast 98 triangles
    // at 4 a clock.
    const gpu::TessellatorStats& st = ts.stats();
    EXPECT_EQ(st.patches.value(), uint64_t(patches));
    EXPECT_EQ(st.domain_points.value(), uint64_t(patches * 64));
    EXPECT_EQ(st.primitives.value(), uint64_t(patches * 98));
    EXPECT_EQ(st.time.busy().value(), uint64_t(patches * 64));
    ASSERT_FALSE(log.got.empty());
    EXPECT_GE(b.cycle(log.got.back().at), uint64_t(patches * 64));
}

// The geometry front end gathers input primitives at primitives_per_clock
// into warps of whole primitives (one lane per invocation), sends them in
// order, and keeps at most warps_in_flight ahead of primitive assembly.
TEST(GeometryBlock, GathersPrimitivesPerClockAndWaitsForPrimitiveAssembly) {
    const std::string vs = "#version 320 es\nin vec4 p; void main() { gl_Position = p; }";
    const std::string gs =
        "#version 320 es\nlayout(points, invocations = 2) in;\n"
        "layout(points, max_vertices = 1) out;\n"
        "void main() { gl_Position = gl_in[0].gl_Position; EmitVertex(); }\n";
    const std::string fs =
        "#version 320 es\nprecision mediump float; out vec4 c; void main() { c = vec4(1.0); }";
    const int points = 40;
    HeldDraw d({{GL_VERTEX_SHADER, vs}, {GL_GEOMETRY_SHADER, gs}, {GL_FRAGMENT_SHADER, fs}},
               GL_POINTS, points);
    ASSERT_TRUE(d.state.geometry);
    func::DrawRun& run = *d.run;
    const size_t per_warp = run.geometry_prims_per_warp();
    ASSERT_EQ(per_warp, run.warp_width() / 2) << "two invocations a primitive";
    const size_t warps = (points + per_warp - 1) / per_warp;
    ASSERT_GE(warps, 3u);

    Bench b;
    gpu::GeometryParams p;
    p.primitives_per_clock = 0.5;
    p.warps_in_flight = 2;
    gpu::GeometryFront gf("geometry", b.ctx, p);
    sc_core::sc_fifo<gpu::DrawJob> in("in", 2);
    sc_core::sc_fifo<gpu::WarpJob> cores("cores", 16);
    ProgressLog log;
    gf.in(in);
    gf.to_cores(cores);
    gf.progress.bind(log);
    std::vector<std::pair<size_t, gpu::Tick>> sent;
    Script vertex("vertices", b.ctx, [&] {
        for (size_t k = 0; k < run.vertex_batches().size(); ++k) {
            run.shade_vertices(k, nullptr);
            gf.write({gpu::DrawProgress::VertexBatchShaded, &d.state, k});
        }
        in.write({&d.state});
    });
    // A core that shades each warp at once; primitive assembly takes the
    // warps in order, the first only at cycle 1000.
    sc_core::sc_fifo<size_t> shaded("shaded", 64);
    Script core("core", b.ctx, [&] {
        for (size_t n = 0; n < warps; ++n) {
            const gpu::WarpJob j = cores.read();
            ASSERT_EQ(j.kind, gpu::WarpJob::Geometry);
            sent.emplace_back(j.batch, gpu::now_tick());
            run.shade_geometry(j.batch, nullptr);
            shaded.write(j.batch);
        }
    });
    Script clip("clip", b.ctx, [&] {
        gpu::wait_until(b.at(1000));
        for (size_t n = 0; n < warps; ++n) {
            const size_t w = shaded.read();
            run.release_geometry(w);
            gf.write({gpu::DrawProgress::GeometryWarpsTaken, &d.state, w + 1});
        }
    });
    b.run();
    ASSERT_EQ(sent.size(), warps);
    for (size_t k = 0; k < warps; ++k) EXPECT_EQ(sent[k].first, k) << "in order";
    // Two cycles a primitive; warps 0 and 1 go at once, warp 2 (the rest of
    // the points) is gathered only once primitive assembly has taken warp 0.
    EXPECT_EQ(b.cycle(sent[0].second), 2 * per_warp);
    EXPECT_EQ(b.cycle(sent[1].second), 4 * per_warp);
    EXPECT_EQ(b.cycle(sent[2].second), 1000u + 2 * std::min(per_warp, points - 2 * per_warp));
    EXPECT_EQ(gf.stats().primitives.value(), uint64_t(points));
    EXPECT_EQ(gf.stats().warps.value(), uint64_t(warps));
    EXPECT_EQ(gf.stats().time.busy().value(), uint64_t(2 * points));
    EXPECT_GT(gf.stats().time.stall(gpu::GeometryStall::Output).value(), 900u);
    ASSERT_FALSE(log.got.empty());
    EXPECT_EQ(log.got.back().p.kind, gpu::DrawProgress::GeometryDone);
    EXPECT_EQ(log.got.back().p.index, warps);
    // Every invocation emitted its point: two a primitive, in order.
    EXPECT_EQ(run.num_primitives(), size_t(2 * points));
    EXPECT_EQ(run.counters().gs_invocations, uint64_t(2 * points));
}

}  // namespace
}  // namespace gpusim::test

// ---- shading ahead (gpu/common/shade_ahead.hpp) ----------------------------

namespace gpusim::test {
namespace {

// Every fragment warp of a held draw, made as the rasterizer makes them
// (its vertices shaded first).
std::vector<func::FragmentWarp> all_warps(func::DrawRun& run) {
    std::vector<func::FragmentWarp> out;
    for (size_t b = 0; b < run.vertex_batches().size(); ++b) run.shade_vertices(b, nullptr);
    for (size_t k = 0; k < run.num_primitives(); ++k) run.primitive(k);
    for (;;) {
        func::FragmentWarp w;
        if (!run.next_fragment_warp(w, true)) break;
        out.push_back(std::move(w));
    }
    return out;
}

const std::string kTriangles =
    "attribute vec4 p; varying vec4 v; void main() { gl_Position = p; v = p * 3.0; }";

}  // namespace

// A warp handed over to the helper threads and taken back is the warp shaded
// on the simulation thread: its colours, depths, discards and trace.
TEST(ShadeAhead, AWarpTakenBackIsTheWarpShadedHere) {
    const std::string fs =
        "precision highp float; varying vec4 v;\n"
        "void main() {\n"
        "  vec4 c = fract(v * gl_FragCoord.xyxy * 0.01);\n"
        "  if (c.x > 0.9) discard;\n"
        "  gl_FragColor = sqrt(c) + vec4(dFdx(v.x), dFdy(v.y), 0.0, 0.0);\n"
        "}\n";
    HeldDraw d({{GL_VERTEX_SHADER, kTriangles}, {GL_FRAGMENT_SHADER, fs}}, GL_TRIANGLES, 30);
    func::DrawRun& run = *d.run;
    std::vector<func::FragmentWarp> here = all_warps(run);
    ASSERT_GT(here.size(), 4u);
    std::vector<func::FragmentWarp> ahead = here;
    for (uint32_t threads : {1u, 3u}) {
        gpu::ShadeAhead sa(threads, 6);
        std::vector<gpu::ShadeAhead::Task*> tasks;
        for (auto& w : ahead) tasks.push_back(sa.submit(run, w));
        if (threads > 1) {
            // Nothing else takes them: the helpers shade every one (given
            // time; the bound only keeps a broken helper from hanging the test).
            const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(30);
            while (sa.counts().ahead < here.size() && std::chrono::steady_clock::now() < until)
                std::this_thread::sleep_for(std::chrono::milliseconds(1));
            EXPECT_EQ(sa.counts().ahead, here.size());
        }
        for (size_t i = 0; i < here.size(); ++i) {
            isa::WarpTrace trace;
            if (threads == 1) run.shade_fragments(here[i], &trace);
            gpu::ShadeAhead::Task& t = sa.take(tasks[i]);
            EXPECT_TRUE(ahead[i].shaded);
            EXPECT_EQ(ahead[i].color, here[i].color) << "warp " << i;
            EXPECT_EQ(ahead[i].depth, here[i].depth) << "warp " << i;
            EXPECT_EQ(ahead[i].killed, here[i].killed) << "warp " << i;
            if (threads == 1) {
                ASSERT_EQ(t.trace.ops.size(), trace.ops.size()) << "warp " << i;
                for (size_t k = 0; k < trace.ops.size(); ++k) {
                    EXPECT_EQ(t.trace.ops[k].pc, trace.ops[k].pc);
                    EXPECT_EQ(t.trace.ops[k].lanes, trace.ops[k].lanes);
                }
            }
            sa.recycle(&t);
        }
        const gpu::ShadeAhead::Counts c = sa.counts();
        EXPECT_EQ(c.ahead + c.late, here.size());
        // With no helper, each warp is shaded when it is taken.
        if (threads == 1) {
            EXPECT_EQ(c.late, here.size());
        }
        for (auto& w : ahead) w.shaded = false;
    }
}

// The ROP chain: every warp's ROP runs once, in the rasterizer's order,
// whether a helper ran it ahead or the simulation thread when the timing
// model's ROP reached it; the pixels each warp wrote, the target's bytes and
// the draw's counters are those of run.rop() warp by warp on one thread.
// Blending "over" with a varying alpha makes the order show in the bytes.
// A draw whose depth test runs after shading (it may discard) keeps its ROP
// on the simulation thread: the rasterizer's early tests and hierarchical Z
// read what that ROP writes.
TEST(ShadeAhead, TheRopChainRunsEachWarpsRopOnceInTheRasterizersOrder) {
    const std::string fs =
        "precision highp float; varying vec4 v;\n"
        "void main() {\n"
        "  if (fract(v.x * 5.0) > 0.95) discard;\n"
        "  gl_FragColor = vec4(fract(v.xyz), 0.5 + 0.4 * sin(v.y * 7.0));\n"
        "}\n";
    auto blended = [](GlScene& s) {
        s.call("glEnable", {Calls::u(GL_BLEND)});
        s.call("glBlendFunc", {Calls::u(GL_SRC_ALPHA), Calls::u(GL_ONE_MINUS_SRC_ALPHA)});
    };
    auto late_depth = [&](GlScene& s) {
        blended(s);
        s.call("glEnable", {Calls::u(GL_DEPTH_TEST)});
        s.call("glDepthFunc", {Calls::u(GL_LEQUAL)});
        s.call("glClear", {Calls::u(GL_DEPTH_BUFFER_BIT)});  // to 1.0
    };
    struct Setting {
        const char* name;
        std::function<void(GlScene&)> setup;
        bool ahead;
    };
    for (const Setting& st :
         {Setting{"blended", blended, true}, Setting{"late depth", late_depth, false}}) {
        SCOPED_TRACE(st.name);
        using Pixels = std::vector<std::array<int32_t, 4>>;
        auto target_bytes = [](HeldDraw& d) {
            const gcs::SurfaceDesc& c = d.run->targets().color;
            const uint8_t* p = d.scene.gpu().memory().at(c.address, c.bytes());
            return std::vector<uint8_t>(p, p + c.bytes());
        };
        // On one thread, warp by warp.
        HeldDraw ref({{GL_VERTEX_SHADER, kTriangles}, {GL_FRAGMENT_SHADER, fs}}, GL_TRIANGLES, 60,
                     0, st.setup);
        ASSERT_EQ(ref.run->rop_ahead_allowed(), st.ahead);
        const std::vector<uint8_t> before = target_bytes(ref);
        std::vector<func::FragmentWarp> ref_warps = all_warps(*ref.run);
        ASSERT_GT(ref_warps.size(), 8u);
        std::vector<Pixels> ref_pixels;
        std::vector<uint64_t> ref_late;  // each warp's late depth tests
        for (auto& w : ref_warps) {
            ref.run->shade_fragments(w, nullptr);
            const uint64_t late0 = ref.run->counters().late_z_tests;
            ref.run->rop(w);
            ref_pixels.push_back(ref.run->last_rop_pixels());
            ref_late.push_back(ref.run->counters().late_z_tests - late0);
        }
        const std::vector<uint8_t> ref_bytes = target_bytes(ref);
        ASSERT_NE(ref_bytes, before);
        ref.run->finish();
        const func::Counters ref_counters = ref.scene.gpu().totals();
        for (uint32_t threads : {1u, 3u}) {
            SCOPED_TRACE(threads);
            HeldDraw d({{GL_VERTEX_SHADER, kTriangles}, {GL_FRAGMENT_SHADER, fs}}, GL_TRIANGLES, 60,
                       0, st.setup);
            ASSERT_EQ(target_bytes(d), before);
            std::vector<func::FragmentWarp> warps = all_warps(*d.run);
            ASSERT_EQ(warps.size(), ref_warps.size());
            gpu::ShadeAhead sa(threads, 6);
            std::vector<gpu::ShadeAhead::Task*> tasks;
            for (auto& w : warps) tasks.push_back(sa.submit(*d.run, w));
            if (threads > 1 && st.ahead) {
                // Nothing else runs them: the helpers shade every warp and
                // then run every ROP, in order (the bound only keeps a
                // broken helper from hanging the test).
                const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(30);
                while (sa.counts().rop_ahead < warps.size() &&
                       std::chrono::steady_clock::now() < until)
                    std::this_thread::sleep_for(std::chrono::milliseconds(1));
                EXPECT_EQ(sa.counts().rop_ahead, warps.size());
            }
            for (size_t i = 0; i < warps.size(); ++i) {
                sa.recycle(&sa.take(tasks[i]));
                const gpu::ShadeAhead::RopResult r = sa.rop_next(warps[i]);
                ASSERT_NE(r.pixels, nullptr);
                EXPECT_EQ(*r.pixels, ref_pixels[i]) << "warp " << i;
                EXPECT_EQ(r.late_z_tests, ref_late[i]) << "warp " << i;
            }
            EXPECT_TRUE(target_bytes(d) == ref_bytes);
            // A helper runs none of them when the draw's tests are late,
            // and none without helpers.
            if (!st.ahead || threads == 1) {
                EXPECT_EQ(sa.counts().rop_ahead, 0u);
            }
            d.run->finish();
            const func::Counters c = d.scene.gpu().totals();
            EXPECT_EQ(c.pixels_written, ref_counters.pixels_written);
            EXPECT_EQ(c.pixels_blended, ref_counters.pixels_blended);
            EXPECT_EQ(c.ps_invocations, ref_counters.ps_invocations);
            EXPECT_EQ(c.ps_discards, ref_counters.ps_discards);
            EXPECT_EQ(c.samples_passed, ref_counters.samples_passed);
            EXPECT_EQ(c.late_z_tests, ref_counters.late_z_tests);
            EXPECT_GT(c.ps_discards, 0u);
            EXPECT_EQ(c.late_z_tests > 0, !st.ahead);
        }
    }
}

// Shading that fails on a helper (here a loop that never ends, past the
// interpreter's bound) fails when the warp's core takes it, with the
// interpreter's message, as it would have on the simulation thread.
TEST(ShadeAhead, AnErrorOnAHelperIsRaisedWhenTheWarpIsTaken) {
    const std::string fs =
        "precision highp float; uniform float u; varying vec4 v;\n"
        "void main() {\n"
        "  float s = 0.0;\n"
        "  for (int i = 0; i >= 0; i += int(u)) s += v.x;\n"
        "  gl_FragColor = vec4(s);\n"
        "}\n";
    HeldDraw d({{GL_VERTEX_SHADER, kTriangles}, {GL_FRAGMENT_SHADER, fs}}, GL_TRIANGLES, 3);
    func::DrawRun& run = *d.run;
    std::vector<func::FragmentWarp> warps = all_warps(run);
    ASSERT_FALSE(warps.empty());
    gpu::ShadeAhead sa(2, 6);
    gpu::ShadeAhead::Task* t = sa.submit(run, warps[0]);
    try {
        sa.take(t);
        FAIL() << "no error";
    } catch (const std::exception& e) {
        EXPECT_NE(std::string(e.what()).find("a loop ran more than"), std::string::npos)
            << e.what();
    }
}

}  // namespace gpusim::test
