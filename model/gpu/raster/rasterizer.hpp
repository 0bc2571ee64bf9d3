#pragma once

// The rasterizer: triangle setup, traversal in quads, Hi-Z and early-Z
// rates (pipelined: the slowest sets the pace), early Z's lines through the
// depth cache (its `depth` port); sends fragment warps to the cores as
// their quads pass the early tests, and reports when a draw's last warp is out.

#include "gpu/common/ports.hpp"
#include "gpu/raster/params.hpp"

namespace gpusim::gpu {

GPUSIM_STALLS(RasterStall, Memory, Output)

class Rasterizer : public sc_core::sc_module {
  public:
    Rasterizer(sc_core::sc_module_name n, Context& ctx, const RasterizerParams& p);

    sc_core::sc_fifo_in<PrimWork> in;
    MemPort depth;
    WarpPort to_cores;
    ProgressPort progress;  // Rasterized

    const BlockTime<RasterStall>& time() const { return time_; }

  private:
    void run();
    Context& ctx_;
    double tri_rate_;
    uint32_t quad_rate_, hiz_rate_, early_rate_;
    Distributor cores_;
    uint64_t sent_ = 0;  // fragment warps sent, over every draw: the ROP's order
    MemWaiter mem_;
    BlockTime<RasterStall> time_;  // busy: setting up, traversing and early-testing
};

}  // namespace gpusim::gpu
