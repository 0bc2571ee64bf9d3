#pragma once

// Primitive assembly, clipping and culling: for each primitive of a draw,
// waits until the vertices it uses are shaded (it listens to the cores' and
// the tessellator's progress), then assembles, clips and culls it through
// the functional DrawRun (primitives per clock) and sends what the
// rasterizer must charge.

#include "gpu/clip/params.hpp"
#include "gpu/protocol.hpp"

namespace gpusim::gpu {

GPUSIM_STALLS(ClipStall, Vertex, Output)

class PrimitiveAssembly : public sc_core::sc_module, public ProgressListener {
  public:
    PrimitiveAssembly(sc_core::sc_module_name n, Context& ctx, const PrimitiveAssemblyParams& p);

    sc_core::sc_fifo_in<DrawJob> in;
    sc_core::sc_fifo_out<PrimWork> out;
    // Primitives taken from the tessellator's output, and geometry warps
    // taken (for their back-pressure).
    ProgressPort progress;

    // Shaded vertex and evaluation batches, and the tessellator's progress.
    void write(const DrawProgress& p) override;
    const BlockTime<ClipStall>& time() const { return time_; }

  private:
    void run();
    void follow(DrawState* d);  // the draw whose batches it tracks
    Context& ctx_;
    double per_prim_;
    uint32_t line_shift_;
    int64_t following_ = -1;  // the draw's index
    ShadedBatches vertices_, domain_;
    bool tess_done_ = false;
    // Geometry warps shaded, and their number once the front end has sent all.
    std::vector<uint8_t> geometry_shaded_;
    size_t geometry_warps_ = SIZE_MAX;
    sc_core::sc_event progress_;
    BlockTime<ClipStall> time_;  // busy: assembling, clipping and culling
};

}  // namespace gpusim::gpu
