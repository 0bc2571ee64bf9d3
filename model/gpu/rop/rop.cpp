#include "gpu/rop/rop.hpp"

#include <algorithm>
#include <bit>

namespace gpusim::gpu {

Rop::Rop(sc_core::sc_module_name n, Context& ctx, const RopParams& p, uint32_t line_bytes)
    : sc_module(n),
      in("in"),
      color("color"),
      depth("depth"),
      progress("progress"),
      order("order"),
      ctx_(ctx),
      px_rate_(p.pixels_per_clock),
      blend_rate_(p.blend_pixels_per_clock),
      line_shift_(uint32_t(std::countr_zero(line_bytes))),
      in_flight_(std::max<size_t>(1, p.warps_in_flight)) {
    for (size_t i = 0; i < in_flight_; ++i) {
        waiters_.push_back(std::make_unique<MemWaiter>());
        free_.push_back(waiters_.back().get());
    }
    st_.time = ctx.block<RopStall>(basename(), ctx.core, "testing, blending and writing pixels");
    st_.declare(ctx.stats, basename());
    SC_HAS_PROCESS(Rop);
    SC_THREAD(run);
}

void Rop::run() {
    ctx_.guard([&] {
        for (;;) {
            // Nothing new: the outstanding warps finish.
            while (!pending_.empty() && in.num_available() == 0) complete_oldest();
            FragmentDone f = in.read();
            waiting_.emplace(f.order, f);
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
    if (int64_t(f.draw->index) != draw_) {
        draw_ = int64_t(f.draw->index);
        order->rop_starts(draw_);
    }
    // The warp's functional ROP: here, or already on a host thread (the
    // same work in the same order: ShadeAhead's ROP chain).
    const std::vector<std::array<int32_t, 4>>* pixels = &run.last_rop_pixels();
    uint64_t late;
    if (ctx_.shade) {
        const ShadeAhead::RopResult r = ctx_.shade->rop_next(*f.warp);
        pixels = r.pixels;
        late = r.late_z_tests;
    } else {
        const uint64_t late0 = run.counters().late_z_tests;
        run.rop(*f.warp);
        late = run.counters().late_z_tests - late0;
    }
    const SurfaceLines depth_lines(run.targets().depth, line_shift_);
    std::array<SurfaceLines, gcs::kMaxColorTargets> color_lines;
    for (uint32_t t = 0; t < gcs::kMaxColorTargets; ++t)
        color_lines[t] = SurfaceLines(run.color_target(t), line_shift_);
    std::vector<std::pair<uint64_t, bool>> clines;  // line, blended
    uint64_t written = 0, blended = 0;
    for (const auto& px : *pixels) {
        ++written;
        const bool blend = (px[2] & 1) != 0;
        blended += blend;
        const SurfaceLines& c = color_lines[size_t(px[3])];
        if (c.valid) clines.emplace_back(c.line(px[0], px[1], uint32_t(px[2]) >> 1), blend);
    }
    std::sort(clines.begin(), clines.end());
    std::vector<uint64_t> dlines;
    if (late && depth_lines.valid) {
        // Each covered sample's slot (the pixel when single-sampled).
        const gcs::SampleGrid g = run.targets().depth.grid();
        for (const func::Quad& q : f.warp->quads) {
            const uint32_t layer = run.primitive_layer(q.prim);
            for (uint32_t k = 0; k < 4; ++k)
                for (uint32_t s = 0; s < g.x * g.y; ++s)
                    if (q.smask[k] >> s & 1) {
                        const auto [sx, sy] =
                            g.slot(q.x + int32_t(k & 1), q.y + int32_t(k >> 1), s);
                        dlines.push_back(depth_lines.line(sx, sy, layer));
                    }
        }
    }
    std::sort(dlines.begin(), dlines.end());
    dlines.erase(std::unique(dlines.begin(), dlines.end()), dlines.end());
    st_.pixels_written += written;
    st_.pixels_blended += blended;
    st_.late_z_tests += late;
    const uint64_t color_cycles =
        (written - blended + px_rate_ - 1) / px_rate_ + (blended + blend_rate_ - 1) / blend_rate_;
    const uint64_t cycles = std::max<uint64_t>({1, color_cycles, (late + px_rate_ - 1) / px_rate_});
    if (free_.empty()) complete_oldest();
    MemWaiter& mem = *free_.back();
    free_.pop_back();
    const Tick t = clk.edge_at_or_after(now_tick());
    for (uint64_t l : dlines) mem.request(depth, {l, true, false, Client::Depth}, t);
    for (size_t i = 0; i < clines.size(); ++i) {
        if (i && clines[i].first == clines[i - 1].first) continue;
        // A blended line is read; a plain write is posted (the cache fetches on a miss).
        bool any_blend = false;
        for (size_t k = i; k < clines.size() && clines[k].first == clines[i].first; ++k)
            any_blend |= clines[k].second;
        if (any_blend)
            mem.request(color, {clines[i].first, true, false, Client::Color}, t);
        else
            color->request({clines[i].first, true, false, Client::Color}, t);
    }
    ctx_.busy(st_.time, t, cycles, &f.draw->busy);
    wait_until(t + cycles * clk.period);
    pending_.emplace_back(&mem, f);
    if (pending_.size() >= in_flight_) complete_oldest();
}

void Rop::complete_oldest() {
    const Clock& clk = ctx_.core;
    auto [mem, f] = pending_.front();
    pending_.pop_front();
    const Tick t1 = now_tick();
    mem->wait_all();
    st_.time.stall(RopStall::Memory) += clk.cycle_of(now_tick() - t1);
    free_.push_back(mem);
    ctx_.warps.give_back(f.warp);
    progress.write({DrawProgress::FragmentWarpRetired, f.draw, 0});
}

}  // namespace gpusim::gpu
