#pragma once

// Primitive assembly, clipping and culling: for each primitive of a draw,
// waits until the vertices it uses are shaded (it listens to the cores' and
// the tessellator's progress), then assembles, clips and culls it through
// the functional DrawRun (primitives per clock) and sends what the
// rasterizer must charge.

#include "gpu/clip/params.hpp"
#include "gpu/protocol.hpp"

namespace gpusim::gpu {

// Interlock: an earlier draw's late depth or stencil tests (DrawState::depth_after).
GPUSIM_STALLS(ClipStall, Vertex, Output, Interlock)

class PrimitiveAssembly : public sc_core::sc_module, public ProgressListener {
  public:
    PrimitiveAssembly(sc_core::sc_module_name n, Context& ctx, const PrimitiveAssemblyParams& p);

    sc_core::sc_fifo_in<DrawJob> in;
    sc_core::sc_fifo_out<PrimWork> out;
    // Primitives taken from the tessellator's output, and geometry warps
    // taken (for their back-pressure).
    ProgressPort progress;

    // Which draws have left the pipe (the command processor).
    sc_core::sc_port<DrawRetirement> retirement;
    // Shaded vertex and evaluation batches, and the tessellator's progress.
    void write(const DrawProgress& p) override;
    const BlockTime<ClipStall>& time() const { return time_; }

  private:
    void run();
    struct Track {
        ShadedBatches vertices, domain;
        bool tess_done = false;
        // Geometry warps shaded, and their number once the front end has sent all.
        std::vector<uint8_t> geometry_shaded;
        size_t geometry_warps = SIZE_MAX;
    };
    Track* follow(DrawState* d);  // the draw's batches and progress (null: done with it)
    Context& ctx_;
    double per_prim_;
    uint32_t line_shift_;
    DrawTracks<Track> tracks_;
    sc_core::sc_event progress_;
    BlockTime<ClipStall> time_;  // busy: assembling, clipping and culling
};

}  // namespace gpusim::gpu
