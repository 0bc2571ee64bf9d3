#include "gpu/gpu.hpp"

#include <fmt/format.h>

#include <bit>
#include <cstdlib>

#include "common/error.hpp"
#include "gpu/cache/cache_module.hpp"
#include "gpu/clip/primitive_assembly.hpp"
#include "gpu/common/shared_fifo.hpp"
#include "gpu/common/timeline_windows.hpp"
#include "gpu/cp/command_processor.hpp"
#include "gpu/cp/host.hpp"
#include "gpu/geometry/geometry.hpp"
#include "gpu/memory/memory_controller.hpp"
#include "gpu/policy/adaptive.hpp"
#include "gpu/policy/draw_sampling.hpp"
#include "gpu/policy/frame_sampling.hpp"
#include "gpu/raster/rasterizer.hpp"
#include "gpu/rop/rop.hpp"
#include "gpu/shader_core/shader_core.hpp"
#include "gpu/tessellator/tessellator.hpp"
#include "gpu/vertex_fetch/vertex_fetch.hpp"

namespace gpusim::gpu {

using config::Fidelity;

Gpu::Gpu(const config::GpuParams& p, func::FunctionalGpu& functional, const TraceUsage& usage,
         const SamplingPlan& plan)
    : p_(p), f_(functional), usage_(usage), plan_(plan) {
    if (p.fidelity == Fidelity::Functional)
        fail(
            "the SystemC GPU runs at the approximate, detailed or adaptive fidelity, not "
            "functional");
    ::setenv("SYSTEMC_DISABLE_COPYRIGHT_MESSAGE", "1", 1);
    sc_core::sc_set_time_resolution(1, sc_core::SC_FS);
    sc_core::sc_report_handler::set_actions(sc_core::SC_INFO, sc_core::SC_DO_NOTHING);
    build();
}

Gpu::~Gpu() = default;

// Builds every block in a fixed order (the order of the report's
// blocks_built and of the timeline's tracks), then binds their ports.
void Gpu::build() {
    ctx_.core = Clock::from_mhz("core", p_.core_clock_mhz);
    ctx_.mem = Clock::from_ps("memory", p_.dram.org.tck_ps);
    Topology& t = topology_;
    events_ = std::make_unique<EventQueue>("events");
    ctx_.events = events_.get();
    if (p_.functional.threads > 1) {
        shade_ = std::make_unique<ShadeAhead>(
            p_.functional.threads, uint32_t(std::countr_zero(p_.texture.l1.geometry.line_bytes)));
        ctx_.shade = shade_.get();
    }
    ctx_.declare_texture_formats(usage_.texture_formats);

    // Memory: the DRAM models the fidelity needs (adaptive switches per draw).
    const bool adaptive = p_.fidelity == Fidelity::Adaptive;
    const bool detailed = p_.fidelity == Fidelity::Detailed || adaptive;
    const bool approximate = p_.fidelity == Fidelity::Approximate || adaptive;
    mc_ = std::make_unique<MemoryController>(
        "dram", ctx_, p_.dram, p_.l2.geometry.line_bytes, detailed, approximate,
        detailed ? DramModel::Detailed : DramModel::Approximate);
    t.block("dram", fmt::format("memory controller, {} channels: {}", p_.dram.org.channels,
                                adaptive   ? "bank timing or row-outcome latency, chosen per draw"
                                : detailed ? "bank timing (FR-FCFS, refresh)"
                                           : "row-outcome latency and bus reservations"));
    l2_ = std::make_unique<CacheModule>("l2", ctx_, ctx_.core, p_.l2);
    color_ = std::make_unique<CacheModule>("color_cache", ctx_, ctx_.core, p_.color_cache);
    depth_ = std::make_unique<CacheModule>("depth_cache", ctx_, ctx_.core, p_.depth_cache);
    for (const char* c : {"l2", "color_cache", "depth_cache"}) t.block(c, "cache");
    l2_->below(*mc_);
    t.edge("l2", "dram", "misses and write-backs");
    color_->below(*l2_);
    t.edge("color_cache", "l2", "misses and write-backs");
    depth_->below(*l2_);
    t.edge("depth_cache", "l2", "misses and write-backs");

    // The draw policy: the fidelity's level, wrapped by the sampling method.
    std::unique_ptr<DrawPolicy> level;
    if (adaptive)
        level = std::make_unique<Adaptive>(p_.adaptive, ctx_, p_.dram, mc_->stats(), l2_->stats());
    else
        level =
            std::make_unique<FixedLevel>(detailed ? DramModel::Detailed : DramModel::Approximate);
    if (p_.sampling == config::Sampling::Draws)
        policy_ = std::make_unique<DrawSampling>(std::move(level));
    else if (!plan_.frame_representative.empty())
        policy_ = std::make_unique<FrameSampling>(plan_.frame_representative, std::move(level));
    else
        policy_ = std::move(level);

    host_ = std::make_unique<Host>("host", ctx_, f_.memory());
    cp_ = std::make_unique<CommandProcessor>("cp", ctx_, p_.cp, p_.copy, p_.cores, f_, *policy_);
    t.block("host", "the driver replaying the trace");
    t.block("cp", "command processor");
    t.block("copy", "copy engine (in the command processor)");
    rop_ = std::make_unique<Rop>("rop", ctx_, p_.rop, p_.l2.geometry.line_bytes);
    t.block("rop", "late Z, stencil, blending, colour writes");
    for (uint32_t i = 0; i < p_.cores; ++i) {
        cores_.push_back(std::make_unique<ShaderCore>(fmt::format("core{}", i).c_str(), ctx_,
                                                      p_.core, p_.texture, usage_.textures));
        t.block(fmt::format("core{}", i), usage_.textures
                                              ? "shader core, with its texture unit and texture L1"
                                              : "shader core");
    }
    if (!usage_.textures) t.omitted("texture units", "no program of the trace samples a texture");
    rs_ = std::make_unique<Rasterizer>("raster", ctx_, p_.raster);
    t.block("raster", "setup, traversal, Hi-Z and early Z");
    pa_ = std::make_unique<PrimitiveAssembly>("clip", ctx_, p_.clip);
    t.block("clip", "primitive assembly, clipping and culling");
    if (usage_.tessellation) {
        ts_ = std::make_unique<Tessellator>("tessellator", ctx_, p_.tessellator);
        t.block("tessellator", "domain points and primitives of patches");
    } else {
        t.omitted("tessellator", "the trace draws no patches");
    }
    if (usage_.geometry) {
        gs_ = std::make_unique<GeometryFront>("geometry", ctx_, p_.geometry);
        t.block("geometry", "geometry shader front end: input primitives to warps, in order");
    } else {
        t.omitted("geometry", "no program of the trace has a geometry shader");
    }
    vf_ = std::make_unique<VertexFetch>("vertex_fetch", ctx_, p_.vertex_fetch);
    t.block("vertex_fetch", "index and attribute fetch, with the vertex L1");

    // The queues.
    submissions_ =
        std::make_unique<sc_core::sc_fifo<Submission>>("submissions", int(Host::kInFlight));
    host_->out(*submissions_);
    cp_->in(*submissions_);
    t.edge("host", "cp",
           fmt::format("command buffers in GPU memory ({} in flight)", Host::kInFlight));
    to_vf_ = std::make_unique<sc_core::sc_fifo<DrawJob>>("to_vertex_fetch", 2);
    cp_->to_vertex_fetch(*to_vf_);
    vf_->in(*to_vf_);
    t.edge("cp", "vertex_fetch", "draws");
    to_pa_ = std::make_unique<sc_core::sc_fifo<DrawJob>>("to_clip", 2);
    cp_->to_clip(*to_pa_);
    pa_->in(*to_pa_);
    t.edge("cp", "clip", "draws");
    if (ts_) {
        to_ts_ = std::make_unique<sc_core::sc_fifo<DrawJob>>("to_tessellator", 2);
        cp_->to_tessellator(*to_ts_);
        ts_->in(*to_ts_);
        t.edge("cp", "tessellator", "draws of patches");
    }
    if (gs_) {
        to_gs_ = std::make_unique<sc_core::sc_fifo<DrawJob>>("to_geometry", 2);
        cp_->to_geometry(*to_gs_);
        gs_->in(*to_gs_);
        t.edge("cp", "geometry", "draws with a geometry shader");
    }
    to_rs_ = std::make_unique<sc_core::sc_fifo<PrimWork>>("to_raster", int(p_.raster.queue_depth));
    pa_->out(*to_rs_);
    rs_->in(*to_rs_);
    t.edge("clip", "raster", "primitives");
    to_rop_ = std::make_unique<SharedFifo<FragmentDone>>("to_rop", int(p_.rop.queue_depth));
    rop_->in(*to_rop_);
    connect_cores();

    // Memory ports.
    cp_->memory(*l2_);
    cp_->rop_caches(*color_);
    cp_->rop_caches(*depth_);
    cp_->dram(*mc_);
    t.edge("cp", "l2", "command fetch, constants, copies, uploads and clears");
    t.edge("cp", "color_cache", "cleaned before copies and presents");
    t.edge("cp", "depth_cache", "cleaned before copies and presents");
    t.edge("cp", "dram", "the DRAM model of each draw");
    vf_->memory(*l2_);
    t.edge("vertex_fetch", "l2", "vertex L1 misses");
    rs_->depth(*depth_);
    t.edge("raster", "depth_cache", "early Z");
    rop_->color(*color_);
    rop_->depth(*depth_);
    t.edge("rop", "color_cache", "colour reads and writes");
    t.edge("rop", "depth_cache", "late Z");

    // Progress, in the order each listener is told: primitive assembly and
    // the tessellator first, then the command processor.
    for (auto& c : cores_) {
        c->progress.bind(*pa_);
        if (ts_) c->progress.bind(*ts_);
        if (gs_) c->progress.bind(*gs_);
        c->progress.bind(*cp_);
    }
    if (ts_) {
        ts_->progress.bind(*pa_);
        pa_->progress.bind(*ts_);
        t.edge("tessellator", "clip", "progress: evaluation batches and primitives made");
        t.edge("clip", "tessellator", "progress: primitives taken");
    }
    if (gs_) {
        gs_->progress.bind(*pa_);
        pa_->progress.bind(*gs_);
        t.edge("geometry", "clip", "progress: geometry warps sent");
        t.edge("clip", "geometry", "progress: geometry warps taken");
        if (ts_) {
            ts_->progress.bind(*gs_);
            t.edge("tessellator", "geometry", "progress: evaluation batches and primitives made");
        }
    }
    rs_->progress.bind(*cp_);
    pa_->retirement(*cp_);
    rop_->order(*cp_);
    t.edge("cp", "clip", "retirement: early tests after an earlier draw's late ones");
    t.edge("rop", "cp", "a draw's first pixels (snapshots of the calls before it)");
    rop_->progress.bind(*cp_);
    t.edge("cores",
           fmt::format("clip, {}{}cp", ts_ ? "tessellator, " : "", gs_ ? "geometry, " : ""),
           "progress: warps shaded");
    t.edge("raster", "cp", "progress: a draw's last fragment warp sent");
    t.edge("rop", "cp", "progress: fragment warps retired");

    // What the report reads.
    stats_.cp = &cp_->stats();
    stats_.l2 = &l2_->stats();
    stats_.dram = &mc_->stats();
    stats_.rop = &rop_->stats();
    stats_.tessellator = ts_ ? &ts_->stats() : nullptr;
    stats_.geometry = gs_ ? &gs_->stats() : nullptr;
    for (auto& c : cores_) {
        stats_.cores.push_back(&c->stats());
        if (const TextureUnit* tu = c->texture_unit()) {
            stats_.texture_units.push_back(&tu->stats());
            stats_.caches.push_back({"texture_l1", true, &tu->l1().stats()});
        }
    }
    stats_.caches.push_back({"vertex_l1", true, &vf_->l1().stats()});
    stats_.caches.push_back({"color_cache", true, &color_->stats()});
    stats_.caches.push_back({"depth_cache", true, &depth_->stats()});
    stats_.caches.push_back({"l2", false, &l2_->stats()});
}

// Each core's input queue takes warps from vertex fetch, the rasterizer and
// the tessellator; its shaded fragment warps go to the ROP's queue.
void Gpu::connect_cores() {
    Topology& t = topology_;
    for (size_t i = 0; i < cores_.size(); ++i) {
        ShaderCore& c = *cores_[i];
        const std::string name = fmt::format("core{}", i);
        core_queues_.push_back(std::make_unique<SharedFifo<WarpJob>>((name + "_in").c_str(),
                                                                     int(p_.core.queue_depth)));
        SharedFifo<WarpJob>& q = *core_queues_.back();
        c.in(q);
        vf_->to_cores(q);
        rs_->to_cores(q);
        if (ts_) ts_->to_cores(q);
        if (gs_) gs_->to_cores(q);
        c.to_rop(*to_rop_);
        c.memory(*l2_);
        t.edge("vertex_fetch", name, "vertex batches");
        t.edge("raster", name, "fragment warps");
        if (ts_) t.edge("tessellator", name, "control warps and evaluation batches");
        if (gs_) t.edge("geometry", name, "geometry warps");
        t.edge(name, "rop", "shaded fragment warps");
        if (usage_.textures) t.edge(name, "l2", "texture L1 misses");
    }
}

const RecordLog<Interval>& Gpu::draws() const {
    return cp_->draws();
}
const DrawTally& Gpu::draw_tally() const {
    return cp_->draw_tally();
}
void Gpu::on_frame(std::function<void(uint32_t)> fn) {
    cp_->on_frame = std::move(fn);
}
std::optional<std::pair<Tick, Tick>> Gpu::query_time(uint64_t number) const {
    return cp_->query_time(number);
}
void Gpu::forget_query(uint64_t number) {
    cp_->forget_query(number);
}
void Gpu::release_draws_before(size_t n) {
    if (tl_opts_) return;
    cp_->release_draws_before(n);
}
const std::vector<Interval>& Gpu::frames() const {
    return cp_->frames();
}

void Gpu::run(std::function<void(gcs::PacketSink&)> produce) {
    host_->produce = std::move(produce);
    if (tl_opts_) {
        if (!plan_.frame_representative.empty() || p_.sampling == config::Sampling::Draws)
            fail("--timeline needs a run without sampling");
        std::vector<uint64_t> start(tl_counters_.size(), 0);
        tl_ = std::make_unique<TimelineWindows>(ctx_.core.tick_of(tl_opts_->interval_cycles),
                                                tl_opts_->max_windows, start, 0);
        time_observer.fn = [](void* g) { static_cast<Gpu*>(g)->timeline_sample(); };
        time_observer.arg = this;
        time_observer.next = tl_->interval();
    }
    sc_core::sc_start();
    if (ctx_.error) std::rethrow_exception(ctx_.error);
    if (!cp_->finished())
        fail("the simulation stopped before the command stream ended (a deadlock in the model)");
    total_ = cp_->total();
    if (tl_) {
        time_observer = {};
        // The last window ends with the run, on the run's own final figures.
        std::vector<uint64_t> v(tl_counters_.size());
        for (size_t i = 0; i < v.size(); ++i) v[i] = tl_counters_[i].in(total_.after);
        std::vector<double> g(tl_gauges_.size());
        for (size_t i = 0; i < g.size(); ++i) g[i] = tl_gauges_[i].read();
        tl_->close(total_.end, v, g);
    }
    // With sampling, the whole run is the sum of its frames, extrapolated ones included.
    const std::vector<Interval>& frames = cp_->frames();
    bool estimated = cp_->draw_tally().any_estimated;
    for (const auto& f : frames)
        estimated |= f.level == Level::Estimated;  // a warm-up frame's draws ran detailed
    if (estimated) {
        Interval t;
        t.level = Level::Estimated;
        t.before.assign(total_.after.size(), 0);
        t.after.assign(total_.after.size(), 0);
        for (size_t i = 0; i < frames.size(); ++i) {
            const Interval& f = frames[i].from >= 0 && frames[i].level == Level::Estimated
                                    ? frames[size_t(frames[i].from)]
                                    : frames[i];
            if (f.after.empty()) continue;
            t.end += f.end - f.start;
            for (size_t k = 0; k < f.after.size(); ++k) t.after[k] += f.after[k] - f.before[k];
        }
        total_ = std::move(t);
    }
}

std::vector<std::string> Gpu::blocks_built() const {
    std::vector<std::string> out;
    for (const auto& b : ctx_.blocks) out.push_back(b.name);
    return out;
}

}  // namespace gpusim::gpu
