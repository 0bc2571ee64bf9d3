#include "gpu/policy/frame_sampling.hpp"

namespace gpusim::gpu {

DrawPolicy::FrameRole FrameSampling::role(const std::vector<int64_t>& rep, uint32_t f) {
    if (f >= rep.size() || rep[f] == int64_t(f)) return FrameRole::Simulated;
    if (f + 1 < rep.size() && rep[f + 1] == int64_t(f) + 1) return FrameRole::Warmup;
    return FrameRole::Skipped;
}

}  // namespace gpusim::gpu
