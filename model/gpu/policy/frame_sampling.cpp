#include "gpu/policy/frame_sampling.hpp"

namespace gpusim::gpu {

DrawPolicy::FrameRole FrameSampling::frame(uint32_t f) const {
    if (f >= rep_.size() || rep_[f] == int64_t(f)) return FrameRole::Simulated;
    if (f + 1 < rep_.size() && rep_[f + 1] == int64_t(f) + 1) return FrameRole::Warmup;
    return FrameRole::Skipped;
}

}  // namespace gpusim::gpu
