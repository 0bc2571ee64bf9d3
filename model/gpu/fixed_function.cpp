#include "gpu/fixed_function.hpp"

#include <algorithm>
#include <cmath>
#include <deque>

namespace gpusim::gpu {

using sc_core::wait;

uint64_t Distributor::send(const WarpJob& j, const Clock& clk) {
    const Tick t0 = now_tick();
    for (;;) {
        for (size_t k = 0; k < queues_.size(); ++k) {
            const size_t i = (next_ + k) % queues_.size();
            if (queues_[i]->nb_write(j)) {
                next_ = i + 1;
                return clk.cycle_of(now_tick() - t0);
            }
        }
        sc_core::sc_event_or_list any;
        for (auto* q : queues_) any |= q->data_read_event();
        wait(any);
    }
}

void MemWaiter::request(MemTarget& t, const MemRequest& r, Tick at) {
    MemRequest q = r;
    q.sink = this;
    const Tick ready = t.request(q, at);
    if (ready == kNeverTick)
        ++outstanding_;
    else
        ready_ = std::max(ready_, ready);
}

void MemWaiter::wait_all() {
    while (outstanding_) wait(ev_);
    wait_until(ready_);
    ready_ = 0;
}

void MemWaiter::mem_response(uint64_t, Tick at) {
    ready_ = std::max(ready_, at);
    if (--outstanding_ == 0) ev_.notify(sc_core::SC_ZERO_TIME);
}

// --- Vertex fetch ------------------------------------------------------------

VertexFetch::VertexFetch(sc_core::sc_module_name n, Context& ctx, const config::GpuConfig& cfg,
                         MemTarget* l2, Distributor& cores)
    : sc_module(n),
      in("in", 2),
      ctx_(ctx),
      rate_(uint32_t(cfg.vf_attributes_per_clock)),
      l1_("vertex_l1", ctx, ctx.core,
          cache_params(cfg.vtx_l1_kb, cfg.vtx_l1_ways, cfg.l2_line, cfg.l2_replacement, 1, 4,
                       cfg.vtx_l1_mshrs, Client::Vertex),
          l2),
      cores_(cores) {
    for (int64_t i = 0; i < cfg.vf_batches_in_flight; ++i)
        batch_mem_.push_back(std::make_unique<MemWaiter>());
    block_ = &ctx.block(basename(), ctx.core, "fetching attributes", {"memory", "output"});
    SC_HAS_PROCESS(VertexFetch);
    SC_THREAD(run);
}

void VertexFetch::run() {
    ctx_.guard([&] {
        const Clock& clk = ctx_.core;
        const uint32_t shift = uint32_t(std::countr_zero(uint64_t(l1_.line_bytes())));
        std::vector<std::pair<uint64_t, uint32_t>> attrs;
        std::vector<uint64_t> lines;
        for (;;) {
            DrawJob job = in.read();
            func::DrawRun& run = *job.draw->run;
            // The index buffer, line by line.
            if (run.index_bytes()) {
                const uint64_t a = run.index_address(), e = a + run.index_bytes();
                const Tick t = clk.edge_at_or_after(now_tick());
                for (uint64_t l = a >> shift; l <= (e - 1) >> shift; ++l)
                    mem_.request(l1_, {l, false, false, Client::Index}, t);
                const Tick t0 = now_tick();
                mem_.wait_all();
                block_->stall("memory") += clk.cycle_of(now_tick() - t0);
            }
            // Attribute fetches of up to batches_in_flight batches overlap;
            // batches go to the cores in order as their data arrives.
            std::deque<std::pair<size_t, MemWaiter*>> flight;
            auto dispatch_oldest = [&] {
                const auto [b, w] = flight.front();
                flight.pop_front();
                const Tick t1 = now_tick();
                w->wait_all();
                block_->stall("memory") += clk.cycle_of(now_tick() - t1);
                block_->stall("output") +=
                    cores_.send({WarpJob::Vertex, job.draw, b, nullptr}, clk);
            };
            const size_t n = run.vertex_batches().size();
            for (size_t b = 0; b < n; ++b) {
                if (flight.size() == batch_mem_.size()) dispatch_oldest();
                run.attribute_addresses(b, attrs);
                lines.clear();
                for (const auto& [addr, bytes] : attrs)
                    for (uint64_t l = addr >> shift; l <= (addr + std::max(bytes, 1u) - 1) >> shift;
                         ++l)
                        lines.push_back(l);
                std::sort(lines.begin(), lines.end());
                lines.erase(std::unique(lines.begin(), lines.end()), lines.end());
                MemWaiter* w = batch_mem_[b % batch_mem_.size()].get();
                const Tick t = clk.edge_at_or_after(now_tick());
                for (uint64_t l : lines) w->request(l1_, {l, false, false, Client::Vertex}, t);
                flight.emplace_back(b, w);
                const uint64_t cycles = std::max<uint64_t>(1, (attrs.size() + rate_ - 1) / rate_);
                ctx_.busy(*block_, t, cycles);
                wait_until(t + cycles * clk.period);
            }
            while (!flight.empty()) dispatch_oldest();
        }
    });
}

// --- Primitive assembly, clipping, culling -------------------------------------

PrimitiveAssembly::PrimitiveAssembly(sc_core::sc_module_name n, Context& ctx,
                                     const config::GpuConfig& cfg, sc_core::sc_fifo<PrimWork>& out)
    : sc_module(n),
      in("in", 2),
      ctx_(ctx),
      per_prim_(1.0 / cfg.pa_primitives_per_clock),
      line_shift_(uint32_t(std::countr_zero(uint64_t(cfg.l2_line)))),
      out_(out) {
    block_ =
        &ctx.block(basename(), ctx.core, "assembling, clipping and culling", {"vertex", "output"});
    SC_HAS_PROCESS(PrimitiveAssembly);
    SC_THREAD(run);
}

void PrimitiveAssembly::vertex_done(DrawState* d, size_t batch) {
    d->batch_done[batch] = 1;
    while (d->done_prefix < d->batch_done.size() && d->batch_done[d->done_prefix]) ++d->done_prefix;
    vertices_.notify(sc_core::SC_ZERO_TIME);
}

void PrimitiveAssembly::evaluation_done(DrawState* d, size_t batch) {
    d->domain_done[batch] = 1;
    while (d->domain_prefix < d->domain_done.size() && d->domain_done[d->domain_prefix])
        ++d->domain_prefix;
    vertices_.notify(sc_core::SC_ZERO_TIME);
}

void PrimitiveAssembly::run() {
    ctx_.guard([&] {
        const Clock& clk = ctx_.core;
        for (;;) {
            DrawJob job = in.read();
            DrawState& d = *job.draw;
            func::DrawRun& run = *d.run;
            const SurfaceLines depth(run.targets().depth, line_shift_);
            double owed = 0;
            for (size_t k = 0;; ++k) {
                // A tessellated draw's primitives appear as the tessellator
                // makes them; their vertices come from evaluation batches.
                if (d.tessellated && k >= run.num_primitives() && !d.tess_done) {
                    const Tick t0 = now_tick();
                    while (k >= run.num_primitives() && !d.tess_done) wait(vertices_);
                    block_->stall("vertex") += clk.cycle_of(now_tick() - t0);
                }
                if (k >= run.num_primitives()) break;
                // Every vertex it uses must be shaded: batches are in order of first use.
                const uint32_t need = run.primitive_needs(k);
                auto ready = [&] {
                    return d.tessellated ? d.domain_ready(need) : d.vertex_ready(need);
                };
                if (!ready()) {
                    const Tick t0 = now_tick();
                    while (!ready()) wait(vertices_);
                    block_->stall("vertex") += clk.cycle_of(now_tick() - t0);
                }
                if (d.tessellated) {
                    d.prims_taken = k + 1;
                    if (on_take) on_take();
                }
                const func::RasterStats rs0 = run.raster_stats();
                const uint64_t hiz0 = run.rop_counters().hiz_tests,
                               early0 = run.counters().early_z_tests;
                const uint64_t made0 = run.counters().c_primitives;
                run.primitive(k);
                PrimWork w;
                w.draw = &d;
                const func::RasterStats& rs1 = run.raster_stats();
                w.triangles = uint32_t(rs1.triangles - rs0.triangles);
                w.tiles = uint32_t(rs1.tiles - rs0.tiles);
                w.quads = uint32_t(rs1.quads - rs0.quads);
                w.hiz_tests = uint32_t(run.rop_counters().hiz_tests - hiz0);
                w.early_tests = uint32_t(run.counters().early_z_tests - early0);
                w.quads_ready = run.quads_ready_total();
                if (depth.valid)
                    for (const auto& [x, y] : run.last_early_tests())
                        w.depth_lines.push_back(depth.line(x, y));
                std::sort(w.depth_lines.begin(), w.depth_lines.end());
                w.depth_lines.erase(std::unique(w.depth_lines.begin(), w.depth_lines.end()),
                                    w.depth_lines.end());
                // One primitive in, and one more for each extra triangle clipping made.
                const uint64_t made = run.counters().c_primitives - made0;
                owed += per_prim_ * double(std::max<uint64_t>(1, made));
                const uint64_t cycles = uint64_t(owed);
                owed -= double(cycles);
                if (cycles) {
                    ctx_.busy(*block_, now_tick(), cycles);
                    wait(to_time(cycles * clk.period));
                }
                if (out_.num_free() == 0) {
                    const Tick t0 = now_tick();
                    out_.write(std::move(w));
                    block_->stall("output") += clk.cycle_of(now_tick() - t0);
                } else {
                    out_.write(std::move(w));
                }
            }
            PrimWork end;
            end.end = true;
            end.draw = &d;
            out_.write(std::move(end));
        }
    });
}

// --- Tessellator -------------------------------------------------------------------

Tessellator::Tessellator(sc_core::sc_module_name n, Context& ctx, const config::GpuConfig& cfg,
                         Distributor& cores, PrimitiveAssembly& pa)
    : sc_module(n),
      in("in", 2),
      ctx_(ctx),
      per_point_(1.0 / cfg.ts_points_per_clock),
      per_prim_(1.0 / cfg.ts_primitives_per_clock),
      patch_buffer_(size_t(cfg.ts_patch_buffer)),
      output_buffer_(size_t(cfg.ts_output_buffer)),
      cores_(cores),
      pa_(pa) {
    block_ = &ctx.block(basename(), ctx.core, "generating domain points and primitives",
                        {"vertex", "control", "output"});
    auto& s = ctx.stats;
    const std::string b = basename();
    patches_ = &s.add(b + ".patches", "patches", "patches received");
    discarded_ =
        &s.add(b + ".discarded", "patches", "patches discarded (an outer level <= 0 or NaN)");
    points_ = &s.add(b + ".domain_points", "points", "domain points generated");
    prims_ = &s.add(b + ".primitives", "primitives", "primitives generated");
    control_warps_ = &s.add(b + ".control_warps", "warps", "control warps sent to the cores");
    evaluation_batches_ =
        &s.add(b + ".evaluation_batches", "batches", "evaluation batches sent to the cores");
    pa_.on_take = [this] { progress(); };
    SC_HAS_PROCESS(Tessellator);
    SC_THREAD(run);
}

void Tessellator::control_done(DrawState* d, size_t warp) {
    d->control_done[warp] = 1;
    progress();
}

void Tessellator::run() {
    ctx_.guard([&] {
        const Clock& clk = ctx_.core;
        for (;;) {
            DrawJob job = in.read();
            DrawState& d = *job.draw;
            func::DrawRun& run = *d.run;
            const size_t patches = run.num_patches(), warps = run.num_control_warps();
            d.control_done.assign(warps, 0);
            auto publish = [&](size_t closed) {
                // Batches complete in order; each goes to the cores at once.
                const size_t first = run.domain_batches().size() - closed;
                for (size_t b = first; b < run.domain_batches().size(); ++b) {
                    d.domain_max_id.push_back(run.domain_batches()[b].max_id);
                    d.domain_done.push_back(0);
                }
                for (size_t b = first; b < run.domain_batches().size(); ++b) {
                    ++*evaluation_batches_;
                    block_->stall("output") +=
                        cores_.send({WarpJob::Evaluation, &d, b, nullptr}, clk);
                }
                pa_.tessellator_progress();
            };
            size_t next_warp = 0;  // control warps sent
            double owed = 0;
            for (size_t p = 0; p < patches; ++p) {
                // Send control warps ahead while their vertices are shaded and
                // the patch buffer has room for their output patches.
                for (;;) {
                    while (next_warp < warps) {
                        // Patches whose output would then be buffered: those
                        // of the warps sent, less the ones tessellated.
                        const size_t buffered =
                            std::min(patches, (next_warp + 1) * run.patches_per_warp()) - p;
                        if (next_warp > run.control_warp_of(p) && buffered > patch_buffer_) break;
                        if (!d.vertex_ready(run.control_warp_needs(next_warp))) break;
                        ++*control_warps_;
                        block_->stall("output") +=
                            cores_.send({WarpJob::Control, &d, next_warp, nullptr}, clk);
                        ++next_warp;
                    }
                    if (d.control_done[run.control_warp_of(p)]) break;
                    const Tick t0 = now_tick();
                    const bool vertex_bound = next_warp <= run.control_warp_of(p);
                    wait(progress_);
                    block_->stall(vertex_bound ? "vertex" : "control") +=
                        clk.cycle_of(now_tick() - t0);
                }
                // Room behind it: primitive assembly has taken enough.
                if (run.num_primitives() - d.prims_taken >= output_buffer_) {
                    // Primitive assembly may be waiting on the vertices of the
                    // partly filled batch: it goes to the cores as it is.
                    publish(run.close_domain_batch() ? 1 : 0);
                    const Tick t0 = now_tick();
                    while (run.num_primitives() - d.prims_taken >= output_buffer_) wait(progress_);
                    block_->stall("output") += clk.cycle_of(now_tick() - t0);
                }
                const func::DrawRun::TessWork w = run.tessellate(p);
                ++*patches_;
                if (w.discarded) ++*discarded_;
                *points_ += w.points;
                *prims_ += w.primitives;
                owed += std::max(per_point_ * w.points, per_prim_ * w.primitives);
                const uint64_t cycles = std::max<uint64_t>(1, uint64_t(owed));
                owed = std::max(0.0, owed - double(cycles));
                const Tick t = clk.edge_at_or_after(now_tick());
                ctx_.busy(*block_, t, cycles);
                wait_until(t + cycles * clk.period);
                if (ctx_.batches.on) ctx_.batches.add(block_, t, t + cycles * clk.period, cycles);
                publish(w.batches_closed);
            }
            publish(run.close_domain_batch() ? 1 : 0);
            d.tess_done = true;
            pa_.tessellator_progress();
        }
    });
}

// --- Rasterizer -------------------------------------------------------------------

Rasterizer::Rasterizer(sc_core::sc_module_name n, Context& ctx, const config::GpuConfig& cfg,
                       CacheModule& depth, Distributor& cores,
                       std::function<void(DrawState*)> progress)
    : sc_module(n),
      in("in", int(cfg.queue_depth)),
      ctx_(ctx),
      tri_rate_(cfg.rs_triangles_per_clock),
      quad_rate_(uint32_t(cfg.rs_quads_per_clock)),
      hiz_rate_(uint32_t(cfg.rs_hiz_quads_per_clock)),
      early_rate_(uint32_t(cfg.rs_early_z_quads_per_clock)),
      depth_(depth),
      cores_(cores),
      progress_(std::move(progress)) {
    block_ = &ctx.block(basename(), ctx.core, "setting up, traversing and early-testing",
                        {"memory", "output"});
    SC_HAS_PROCESS(Rasterizer);
    SC_THREAD(run);
}

void Rasterizer::run() {
    ctx_.guard([&] {
        const Clock& clk = ctx_.core;
        auto ceil_div = [](uint64_t a, uint64_t b) { return (a + b - 1) / b; };
        for (;;) {
            PrimWork p = in.read();
            DrawState& d = *p.draw;
            func::DrawRun& run = *d.run;
            const bool flush = p.end;
            if (!p.end) {
                // Setup, traversal, Hi-Z and early Z are pipelined: the slowest sets the pace.
                const uint64_t cycles = std::max<uint64_t>(
                    {1, uint64_t(std::ceil(double(p.triangles) / tri_rate_)),
                     ceil_div(p.quads, quad_rate_), ceil_div(p.hiz_tests, hiz_rate_),
                     ceil_div(ceil_div(p.early_tests, 4), early_rate_)});
                const Tick t = clk.edge_at_or_after(now_tick());
                for (uint64_t l : p.depth_lines)
                    mem_.request(depth_, {l, true, false, Client::Depth}, t);
                ctx_.busy(*block_, t, cycles);
                wait_until(t + cycles * clk.period);
                const Tick t1 = now_tick();
                mem_.wait_all();
                block_->stall("memory") += clk.cycle_of(now_tick() - t1);
            }
            for (;;) {
                auto* w = new func::FragmentWarp;
                if (!run.next_fragment_warp(*w, flush, flush ? SIZE_MAX : p.quads_ready)) {
                    delete w;
                    break;
                }
                ++d.fragment_warps;
                block_->stall("output") += cores_.send({WarpJob::Fragment, &d, 0, w}, clk);
            }
            if (p.end) {
                d.raster_done = true;
                progress_(&d);
            }
        }
    });
}

// --- ROP -------------------------------------------------------------------------

Rop::Rop(sc_core::sc_module_name n, Context& ctx, const config::GpuConfig& cfg, CacheModule& color,
         CacheModule& depth, std::function<void(DrawState*)> progress)
    : sc_module(n),
      in("in", int(cfg.queue_depth)),
      ctx_(ctx),
      px_rate_(uint32_t(cfg.rop_pixels_per_clock)),
      blend_rate_(uint32_t(cfg.rop_blend_pixels_per_clock)),
      color_(color),
      depth_(depth),
      progress_(std::move(progress)) {
    block_ = &ctx.block(basename(), ctx.core, "testing, blending and writing pixels", {"memory"});
    pixels_ =
        &ctx.stats.add(std::string(basename()) + ".pixels_written", "pixels", "colour writes");
    blended_ = &ctx.stats.add(std::string(basename()) + ".pixels_blended", "pixels",
                              "colour writes that read and blended");
    ztests_ = &ctx.stats.add(std::string(basename()) + ".late_z_tests", "pixels",
                             "depth/stencil tests after shading");
    SC_HAS_PROCESS(Rop);
    SC_THREAD(run);
}

void Rop::run() {
    ctx_.guard([&] {
        for (;;) {
            FragmentDone f = in.read();
            waiting_.emplace(f.warp->sequence, f);
            // Fragments retire in the order they were rasterized.
            for (auto it = waiting_.find(next_); it != waiting_.end(); it = waiting_.find(next_)) {
                const FragmentDone g = it->second;
                waiting_.erase(it);
                ++next_;
                retire(g);
            }
        }
    });
}

void Rop::retire(const FragmentDone& f) {
    const Clock& clk = ctx_.core;
    func::DrawRun& run = *f.draw->run;
    const uint32_t shift = uint32_t(std::countr_zero(uint64_t(color_.line_bytes())));
    const uint64_t late0 = run.counters().late_z_tests;
    run.rop(*f.warp);
    const uint64_t late = run.counters().late_z_tests - late0;
    const SurfaceLines depth(run.targets().depth, shift);
    std::array<SurfaceLines, gcs::kMaxColorTargets> color;
    for (uint32_t t = 0; t < gcs::kMaxColorTargets; ++t)
        color[t] = SurfaceLines(run.color_target(t), shift);
    std::vector<std::pair<uint64_t, bool>> clines;  // line, blended
    uint64_t written = 0, blended = 0;
    for (const auto& px : run.last_rop_pixels()) {
        ++written;
        blended += px[2] != 0;
        const SurfaceLines& c = color[size_t(px[3])];
        if (c.valid) clines.emplace_back(c.line(px[0], px[1]), px[2] != 0);
    }
    std::sort(clines.begin(), clines.end());
    std::vector<uint64_t> dlines;
    if (late && depth.valid) {
        // Each covered sample's slot (the pixel when single-sampled).
        const gcs::SampleGrid g = run.targets().depth.grid();
        for (const func::Quad& q : f.warp->quads)
            for (uint32_t k = 0; k < 4; ++k)
                for (uint32_t s = 0; s < g.x * g.y; ++s)
                    if (q.smask[k] >> s & 1) {
                        const auto [sx, sy] =
                            g.slot(q.x + int32_t(k & 1), q.y + int32_t(k >> 1), s);
                        dlines.push_back(depth.line(sx, sy));
                    }
    }
    std::sort(dlines.begin(), dlines.end());
    dlines.erase(std::unique(dlines.begin(), dlines.end()), dlines.end());
    *pixels_ += written;
    *blended_ += blended;
    *ztests_ += late;
    const uint64_t color_cycles =
        (written - blended + px_rate_ - 1) / px_rate_ + (blended + blend_rate_ - 1) / blend_rate_;
    const uint64_t cycles = std::max<uint64_t>({1, color_cycles, (late + px_rate_ - 1) / px_rate_});
    const Tick t = clk.edge_at_or_after(now_tick());
    for (uint64_t l : dlines) mem_.request(depth_, {l, true, false, Client::Depth}, t);
    for (size_t i = 0; i < clines.size(); ++i) {
        if (i && clines[i].first == clines[i - 1].first) continue;
        // A blended line is read; a plain write is posted (the cache fetches on a miss).
        bool any_blend = false;
        for (size_t k = i; k < clines.size() && clines[k].first == clines[i].first; ++k)
            any_blend |= clines[k].second;
        if (any_blend)
            mem_.request(color_, {clines[i].first, true, false, Client::Color}, t);
        else
            color_.request({clines[i].first, true, false, Client::Color}, t);
    }
    ctx_.busy(*block_, t, cycles);
    wait_until(t + cycles * clk.period);
    const Tick t1 = now_tick();
    mem_.wait_all();
    block_->stall("memory") += clk.cycle_of(now_tick() - t1);
    delete f.warp;
    ++f.draw->warps_retired;
    progress_(f.draw);
}

}  // namespace gpusim::gpu
