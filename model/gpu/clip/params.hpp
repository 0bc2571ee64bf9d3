#pragma once

#include <cstdint>

namespace gpusim::gpu {

struct PrimitiveAssemblyParams {
    double primitives_per_clock = 1.0;  // assembled, clipped and culled
    uint32_t line_bytes = 64;           // the depth cache's line, for the early tests' lines
};

}  // namespace gpusim::gpu
