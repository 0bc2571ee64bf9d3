#pragma once

// The copy engine: uploads, surface copies, mipmap generation and clears,
// through the L2 (its caller's memory port). It runs in the command
// processor's thread, which waits for it: a copy reads some lines (waiting
// for them) and writes others (whole lines, posted) at bytes_per_clock; a
// clear writes whole lines at clear_pixels_per_clock.

#include "gpu/common/ports.hpp"
#include "gpu/cp/params.hpp"

namespace gpusim::gpu {

GPUSIM_STALLS(CopyStall, Memory)

class CopyEngine {
  public:
    CopyEngine(Context& ctx, const CopyEngineParams& p, MemPort& memory);
    // Both return the core cycles the caller waited.
    uint64_t copy(const std::vector<uint64_t>& reads, Client rc,
                  const std::vector<uint64_t>& writes, Client wc);
    // `pixels`: the sample slots cleared.
    uint64_t clear(const std::vector<std::pair<uint64_t, Client>>& lines, uint64_t pixels);
    const BlockTime<CopyStall>& time() const { return time_; }

  private:
    Context& ctx_;
    uint64_t rate_, clear_rate_;
    uint32_t shift_;
    MemPort& memory_;
    MemWaiter waiter_;
    BlockTime<CopyStall> time_;  // busy: copying, uploading and clearing
};

// The lines of the tiles that cover a rectangle of a surface, and of a whole surface.
void rect_lines(const gcs::SurfaceDesc& s, int32_t x, int32_t y, uint32_t w, uint32_t h,
                uint32_t shift, std::vector<uint64_t>& out);
void surface_lines(const gcs::SurfaceDesc& s, uint32_t shift, std::vector<uint64_t>& out);

}  // namespace gpusim::gpu
