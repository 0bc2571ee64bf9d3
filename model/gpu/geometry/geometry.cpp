#include "gpu/geometry/geometry.hpp"

#include <algorithm>

namespace gpusim::gpu {

GeometryFront::GeometryFront(sc_core::sc_module_name n, Context& ctx, const GeometryParams& p)
    : sc_module(n),
      in("in"),
      to_cores("to_cores"),
      progress("progress"),
      ctx_(ctx),
      per_prim_(1.0 / p.primitives_per_clock),
      in_flight_(std::max<size_t>(1, p.warps_in_flight)),
      cores_(to_cores) {
    st_.time = ctx.block<GeometryStall>(basename(), ctx.core, "gathering input primitives");
    st_.declare(ctx.stats, basename());
    SC_HAS_PROCESS(GeometryFront);
    SC_THREAD(run);
}

GeometryFront::Track* GeometryFront::follow(DrawState* d) {
    auto [t, made] = tracks_.of(d);
    if (made)
        for (const auto& b : d->run->vertex_batches()) t->vertices.add(b.max_id);
    return t;
}

void GeometryFront::write(const DrawProgress& p) {
    switch (p.kind) {
        case DrawProgress::VertexBatchShaded:
        case DrawProgress::EvaluationBatchShaded:
        case DrawProgress::DomainBatchesMade:
        case DrawProgress::TessellationDone:
        case DrawProgress::GeometryWarpsTaken:
            break;
        case DrawProgress::TessellatorProgress:
            progress_.notify(sc_core::SC_ZERO_TIME);
            return;
        default:
            return;
    }
    // Only draws with a geometry shader concern it.
    if (!p.draw->geometry) return;
    Track* t = follow(p.draw);
    if (!t) return;
    switch (p.kind) {
        case DrawProgress::VertexBatchShaded:
            t->vertices.done(p.index);
            break;
        case DrawProgress::EvaluationBatchShaded:
            t->domain.done(p.index);
            break;
        case DrawProgress::DomainBatchesMade:
            for (size_t b = t->domain.size(); b < p.index; ++b)
                t->domain.add(p.draw->run->domain_batches()[b].max_id);
            return;
        case DrawProgress::TessellationDone:
            t->tess_done = true;
            break;
        default:
            t->taken = p.index;
            break;
    }
    progress_.notify(sc_core::SC_ZERO_TIME);
}

void GeometryFront::run() {
    ctx_.guard([&] {
        const Clock& clk = ctx_.core;
        for (;;) {
            DrawJob job = in.read();
            DrawState& d = *job.draw;
            Track& tr = *follow(&d);
            func::DrawRun& run = *d.run;
            const size_t per_warp = run.geometry_prims_per_warp();
            double owed = 0;
            size_t w = 0;
            for (;; ++w) {
                // A tessellated draw's input primitives appear as patches
                // are tessellated: a warp goes when it is full, or the last.
                auto known = [&] {
                    return !d.tessellated || tr.tess_done ||
                           run.num_geometry_inputs() >= (w + 1) * per_warp;
                };
                if (!known()) {
                    const Tick t0 = now_tick();
                    while (!known()) wait(progress_);
                    st_.time.stall(GeometryStall::Vertex) += clk.cycle_of(now_tick() - t0);
                }
                if (w >= run.num_geometry_warps()) break;
                // Its vertices shaded, and room for its output.
                const uint32_t need = run.geometry_warp_needs(w);
                auto ready = [&] {
                    return d.tessellated ? tr.domain.ready(need) : tr.vertices.ready(need);
                };
                if (!ready()) {
                    const Tick t0 = now_tick();
                    while (!ready()) wait(progress_);
                    st_.time.stall(GeometryStall::Vertex) += clk.cycle_of(now_tick() - t0);
                }
                if (w >= tr.taken + in_flight_) {
                    const Tick t0 = now_tick();
                    while (w >= tr.taken + in_flight_) wait(progress_);
                    st_.time.stall(GeometryStall::Output) += clk.cycle_of(now_tick() - t0);
                }
                const size_t prims =
                    std::min(run.num_geometry_inputs(), (w + 1) * per_warp) - w * per_warp;
                st_.primitives += prims;
                owed += per_prim_ * double(prims);
                const uint64_t cycles = std::max<uint64_t>(1, uint64_t(owed));
                owed = std::max(0.0, owed - double(cycles));
                const Tick t = clk.edge_at_or_after(now_tick());
                ctx_.busy(st_.time, t, cycles, &d.busy);
                wait_until(t + cycles * clk.period);
                ++st_.warps;
                st_.time.stall(GeometryStall::Output) +=
                    cores_.send({WarpJob::Geometry, &d, w, nullptr}, clk);
            }
            tracks_.finish(&d);
            progress.write({DrawProgress::GeometryDone, &d, w});
        }
    });
}

}  // namespace gpusim::gpu
