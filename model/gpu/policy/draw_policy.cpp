#include "gpu/policy/draw_policy.hpp"

#include <stdexcept>

namespace gpusim::gpu {

uint64_t draw_key(const gcs::DrawPkt& d, const gcs::RegisterFile& regs,
                  const gcs::RenderTargetsPkt& t) {
    uint64_t h = 1469598103934665603ull;
    auto mix = [&](uint64_t v) {
        h ^= v;
        h *= 1099511628211ull;
    };
    mix(regs[gcs::REG_PROGRAM]);
    mix(d.mode);
    mix(d.count);
    mix(d.instances);
    mix(d.index_size);
    mix(t.color.address);
    mix(t.depth.address);
    return h;
}

Interval DrawPolicy::estimate(const DrawInfo&, const func::DrawRecord&) {
    throw std::logic_error("a draw policy chose to estimate a draw it cannot estimate");
}

}  // namespace gpusim::gpu
