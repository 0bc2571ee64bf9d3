#pragma once

#include <cstdint>

namespace gpusim::gpu {

struct GeometryParams {
    double primitives_per_clock = 1.0;  // input primitives gathered into geometry warps
    uint32_t warps_in_flight = 8;       // geometry warps sent and not yet taken by clipping
};

}  // namespace gpusim::gpu
