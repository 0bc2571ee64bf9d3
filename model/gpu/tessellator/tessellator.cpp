#include "gpu/tessellator/tessellator.hpp"

#include <algorithm>

namespace gpusim::gpu {

Tessellator::Tessellator(sc_core::sc_module_name n, Context& ctx, const TessellatorParams& p)
    : sc_module(n),
      in("in"),
      to_cores("to_cores"),
      progress("progress"),
      ctx_(ctx),
      per_point_(1.0 / p.points_per_clock),
      per_prim_(1.0 / p.primitives_per_clock),
      patch_buffer_(p.patch_buffer),
      output_buffer_(p.output_buffer),
      cores_(to_cores) {
    st_.time = ctx.block<TessellatorStall>(basename(), ctx.core,
                                           "generating domain points and primitives");
    st_.declare(ctx.stats, basename());
    SC_HAS_PROCESS(Tessellator);
    SC_THREAD(run);
}

Tessellator::Track* Tessellator::follow(DrawState* d) {
    auto [t, made] = tracks_.of(d);
    if (made) {
        for (const auto& b : d->run->vertex_batches()) t->vertices.add(b.max_id);
        t->control_done.assign(d->run->num_control_warps(), 0);
    }
    return t;
}

void Tessellator::write(const DrawProgress& p) {
    if (p.kind != DrawProgress::VertexBatchShaded && p.kind != DrawProgress::ControlWarpShaded &&
        p.kind != DrawProgress::PrimitivesTaken)
        return;
    // Only draws with patches concern it.
    if (!p.draw->tessellated) return;
    Track* t = follow(p.draw);
    if (!t) return;
    switch (p.kind) {
        case DrawProgress::VertexBatchShaded:
            t->vertices.done(p.index);
            break;
        case DrawProgress::ControlWarpShaded:
            t->control_done[p.index] = 1;
            break;
        default:
            t->prims_taken = p.index;
            break;
    }
    progress_.notify(sc_core::SC_ZERO_TIME);
}

void Tessellator::run() {
    ctx_.guard([&] {
        const Clock& clk = ctx_.core;
        for (;;) {
            DrawJob job = in.read();
            DrawState& d = *job.draw;
            Track& tr = *follow(&d);
            func::DrawRun& run = *d.run;
            const size_t patches = run.num_patches(), warps = run.num_control_warps();
            auto publish = [&](size_t closed) {
                // Batches complete in order; each goes to the cores at once.
                const size_t all = run.domain_batches().size(), first = all - closed;
                progress.write({DrawProgress::DomainBatchesMade, &d, all});
                for (size_t b = first; b < all; ++b) {
                    ++st_.evaluation_batches;
                    st_.time.stall(TessellatorStall::Output) +=
                        cores_.send({WarpJob::Evaluation, &d, b, nullptr}, clk);
                }
                progress.write({DrawProgress::TessellatorProgress, &d, 0});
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
                        if (!tr.vertices.ready(run.control_warp_needs(next_warp))) break;
                        if (!run.has_control_shader()) {
                            // No control shader: the input patches are the
                            // output patches, read where the vertices are.
                            run.shade_control(next_warp, nullptr);
                            tr.control_done[next_warp++] = 1;
                            continue;
                        }
                        ++st_.control_warps;
                        st_.time.stall(TessellatorStall::Output) +=
                            cores_.send({WarpJob::Control, &d, next_warp, nullptr}, clk);
                        ++next_warp;
                    }
                    if (tr.control_done[run.control_warp_of(p)]) break;
                    const Tick t0 = now_tick();
                    const bool vertex_bound = next_warp <= run.control_warp_of(p);
                    wait(progress_);
                    st_.time.stall(vertex_bound ? TessellatorStall::Vertex
                                                : TessellatorStall::Control) +=
                        clk.cycle_of(now_tick() - t0);
                }
                // Room behind it: primitive assembly has taken enough.
                if (run.num_primitives() - tr.prims_taken >= output_buffer_) {
                    // Primitive assembly may be waiting on the vertices of the
                    // partly filled batch: it goes to the cores as it is.
                    publish(run.close_domain_batch() ? 1 : 0);
                    const Tick t0 = now_tick();
                    while (run.num_primitives() - tr.prims_taken >= output_buffer_) wait(progress_);
                    st_.time.stall(TessellatorStall::Output) += clk.cycle_of(now_tick() - t0);
                }
                const func::DrawRun::TessWork w = run.tessellate(p);
                ++st_.patches;
                if (w.discarded) ++st_.discarded;
                st_.domain_points += w.points;
                st_.primitives += w.primitives;
                owed += std::max(per_point_ * w.points, per_prim_ * w.primitives);
                const uint64_t cycles = std::max<uint64_t>(1, uint64_t(owed));
                owed = std::max(0.0, owed - double(cycles));
                const Tick t = clk.edge_at_or_after(now_tick());
                ctx_.busy(st_.time, t, cycles, &d.busy);
                wait_until(t + cycles * clk.period);
                if (ctx_.batches.on)
                    ctx_.batches.add(&st_.time.block(), t, t + cycles * clk.period, cycles);
                publish(w.batches_closed);
            }
            publish(run.close_domain_batch() ? 1 : 0);
            tracks_.finish(&d);
            progress.write({DrawProgress::TessellationDone, &d, 0});
        }
    });
}

}  // namespace gpusim::gpu
