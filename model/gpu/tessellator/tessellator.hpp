#pragma once

// The fixed-function tessellator (tessellated draws): sends control warps
// to the cores as their patches' vertices are shaded, generates each
// patch's domain points and primitives in order (points and primitives per
// clock, a bounded patch buffer ahead of it and a bounded primitive buffer
// behind it), and sends evaluation batches to the cores. It listens to the
// cores (vertex batches, control warps) and to primitive assembly
// (primitives taken); it tells primitive assembly of new batches and
// primitives.

#include "gpu/common/ports.hpp"
#include "gpu/tessellator/params.hpp"

namespace gpusim::gpu {

#define GPUSIM_TESSELLATOR_STATS(X)                                           \
    X(patches, "patches", "patches received")                                 \
    X(discarded, "patches", "patches discarded (an outer level <= 0 or NaN)") \
    X(domain_points, "points", "domain points generated")                     \
    X(primitives, "primitives", "primitives generated")                       \
    X(control_warps, "warps", "control warps sent to the cores")              \
    X(evaluation_batches, "batches", "evaluation batches sent to the cores")
GPUSIM_STALLS(TessellatorStall, Vertex, Control, Output)

struct TessellatorStats {
    GPUSIM_STATS(GPUSIM_TESSELLATOR_STATS)
    BlockTime<TessellatorStall> time;  // busy: generating domain points and primitives
};

class Tessellator : public sc_core::sc_module, public ProgressListener {
  public:
    Tessellator(sc_core::sc_module_name n, Context& ctx, const TessellatorParams& p);

    sc_core::sc_fifo_in<DrawJob> in;
    WarpPort to_cores;
    ProgressPort progress;  // batches made, primitives out, done

    // Shaded vertex batches and control warps; primitives taken.
    void write(const DrawProgress& p) override;
    const TessellatorStats& stats() const { return st_; }

  private:
    void run();
    struct Track {
        ShadedBatches vertices;
        std::vector<uint8_t> control_done;
        size_t prims_taken = 0;
    };
    Track* follow(DrawState* d);
    Context& ctx_;
    double per_point_, per_prim_;
    size_t patch_buffer_, output_buffer_;
    Distributor cores_;
    DrawTracks<Track> tracks_;
    sc_core::sc_event progress_;
    TessellatorStats st_;
};

}  // namespace gpusim::gpu
