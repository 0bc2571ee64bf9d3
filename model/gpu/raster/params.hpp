#pragma once

#include <cstdint>

namespace gpusim::gpu {

struct RasterizerParams {
    double triangles_per_clock = 1.0;  // setup
    uint32_t quads_per_clock = 4;      // traversal
    uint32_t hiz_quads_per_clock = 16;
    uint32_t early_z_quads_per_clock = 4;
    uint32_t queue_depth = 16;  // primitives waiting in its input queue
};

}  // namespace gpusim::gpu
