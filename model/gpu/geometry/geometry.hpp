#pragma once

// The geometry shader front end (draws whose program has a geometry
// shader): gathers each input primitive's vertices, as the vertex (or,
// tessellated, evaluation) batches that hold them are shaded, into
// geometry warps of whole primitives, one lane per invocation, at
// primitives_per_clock; sends them to the cores, at most warps_in_flight
// ahead of primitive assembly, which takes each warp's emitted primitives
// in order. It listens to the cores (batches and geometry warps shaded),
// to the tessellator (primitives made) and to primitive assembly (warps
// taken); it tells primitive assembly how many warps the draw has.

#include "gpu/common/ports.hpp"
#include "gpu/geometry/params.hpp"

namespace gpusim::gpu {

#define GPUSIM_GEOMETRY_STATS(X)                                            \
    X(primitives, "primitives", "input primitives gathered for the shader") \
    X(warps, "warps", "geometry warps sent to the cores")
GPUSIM_STALLS(GeometryStall, Vertex, Output)

struct GeometryStats {
    GPUSIM_STATS(GPUSIM_GEOMETRY_STATS)
    BlockTime<GeometryStall> time;  // busy: gathering input primitives
};

class GeometryFront : public sc_core::sc_module, public ProgressListener {
  public:
    GeometryFront(sc_core::sc_module_name n, Context& ctx, const GeometryParams& p);

    sc_core::sc_fifo_in<DrawJob> in;
    WarpPort to_cores;
    ProgressPort progress;  // GeometryWarpsMade, GeometryDone

    void write(const DrawProgress& p) override;
    const GeometryStats& stats() const { return st_; }

  private:
    void run();
    struct Track {
        ShadedBatches vertices, domain;
        bool tess_done = false;
        size_t taken = 0;  // warps primitive assembly has taken
    };
    Track* follow(DrawState* d);
    Context& ctx_;
    double per_prim_;
    size_t in_flight_;
    Distributor cores_;
    DrawTracks<Track> tracks_;
    sc_core::sc_event progress_;
    GeometryStats st_;
};

}  // namespace gpusim::gpu
