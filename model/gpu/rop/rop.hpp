#pragma once

// The ROP: shaded fragment warps retire in the order they were rasterized
// (late Z, stencil, blending and colour writes through the functional
// DrawRun), pixels per clock, through the colour and depth caches (its
// `color` and `depth` ports). Up to `warps_in_flight` warps' lines may be
// outstanding: the next warp starts while earlier ones' misses are served,
// and a warp has retired once its lines are back.

#include <deque>
#include <map>
#include <memory>
#include <vector>

#include "gpu/common/ports.hpp"
#include "gpu/rop/params.hpp"

namespace gpusim::gpu {

#define GPUSIM_ROP_STATS(X)                                            \
    X(pixels_written, "pixels", "colour writes")                       \
    X(pixels_blended, "pixels", "colour writes that read and blended") \
    X(late_z_tests, "pixels", "depth/stencil tests after shading")
GPUSIM_STALLS(RopStall, Memory)

struct RopStats {
    GPUSIM_STATS(GPUSIM_ROP_STATS)
    BlockTime<RopStall> time;  // busy: testing, blending and writing pixels
};

class Rop : public sc_core::sc_module {
  public:
    Rop(sc_core::sc_module_name n, Context& ctx, const RopParams& p, uint32_t line_bytes);

    sc_core::sc_fifo_in<FragmentDone> in;
    MemPort color, depth;
    ProgressPort progress;                   // FragmentWarpRetired
    sc_core::sc_port<DrawRetirement> order;  // told when a draw's first warp retires

    const RopStats& stats() const { return st_; }

  private:
    void run();
    void retire(const FragmentDone& f);
    // Waits for the oldest outstanding warp's lines; then it has retired.
    void complete_oldest();
    Context& ctx_;
    uint32_t px_rate_, blend_rate_, line_shift_;
    // Shaded out of order, by the order the rasterizer sent them in: warps
    // retire in that order, so each pixel sees draws, and a draw's
    // primitives, in order.
    std::map<uint64_t, FragmentDone> waiting_;
    uint64_t next_ = 0;  // the next warp to retire
    int64_t draw_ = -1;  // the draw of the last warp retired
    // Up to warps_in_flight warps whose colour and depth lines are still on
    // their way (each with its own waiter), oldest first; free waiters.
    std::vector<std::unique_ptr<MemWaiter>> waiters_;
    std::vector<MemWaiter*> free_;
    std::deque<std::pair<MemWaiter*, FragmentDone>> pending_;
    size_t in_flight_;
    RopStats st_;
};

}  // namespace gpusim::gpu
