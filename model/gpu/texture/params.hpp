#pragma once

#include <cstdint>

#include "gpu/cache/params.hpp"

namespace gpusim::gpu {

struct TextureUnitParams {
    uint32_t texels_per_clock = 16;
    uint32_t latency = 40;  // cycles, on an L1 hit
    CacheParams l1;
};

}  // namespace gpusim::gpu
