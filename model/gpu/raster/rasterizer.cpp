#include "gpu/raster/rasterizer.hpp"

#include <algorithm>
#include <cmath>

namespace gpusim::gpu {

Rasterizer::Rasterizer(sc_core::sc_module_name n, Context& ctx, const RasterizerParams& p)
    : sc_module(n),
      in("in"),
      depth("depth"),
      to_cores("to_cores"),
      progress("progress"),
      ctx_(ctx),
      tri_rate_(p.triangles_per_clock),
      quad_rate_(p.quads_per_clock),
      hiz_rate_(p.hiz_quads_per_clock),
      early_rate_(p.early_z_quads_per_clock),
      cores_(to_cores) {
    time_ =
        ctx.block<RasterStall>(basename(), ctx.core, "setting up, traversing and early-testing");
    SC_HAS_PROCESS(Rasterizer);
    SC_THREAD(run);
}

void Rasterizer::run() {
    ctx_.guard([&] {
        const Clock& clk = ctx_.core;
        auto ceil_div = [](uint64_t a, uint64_t b) { return (a + b - 1) / b; };
        size_t warps = 0;  // this draw's, sent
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
                    mem_.request(depth, {l, true, false, Client::Depth}, t);
                ctx_.busy(time_, t, cycles, &d.busy);
                wait_until(t + cycles * clk.period);
                const Tick t1 = now_tick();
                mem_.wait_all();
                time_.stall(RasterStall::Memory) += clk.cycle_of(now_tick() - t1);
            }
            for (;;) {
                func::FragmentWarp* w = ctx_.warps.take();
                if (!run.next_fragment_warp(*w, flush, flush ? SIZE_MAX : p.quads_ready)) {
                    ctx_.warps.give_back(w);
                    break;
                }
                ++warps;
                // Host threads shade it while the timing goes on, unless
                // the draw reads what its own warps write; either way it
                // joins their ROP chain.
                ShadeAhead::Task* shading = nullptr;
                if (ctx_.shade && !run.feedback())
                    shading = ctx_.shade->submit(run, *w);
                else if (ctx_.shade)
                    ctx_.shade->chain(run, *w);
                time_.stall(RasterStall::Output) +=
                    cores_.send({WarpJob::Fragment, &d, size_t(sent_++), w, shading}, clk);
            }
            if (p.end) {
                progress.write({DrawProgress::Rasterized, &d, warps});
                warps = 0;
            }
        }
    });
}

}  // namespace gpusim::gpu
