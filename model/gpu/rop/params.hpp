#pragma once

#include <cstdint>

namespace gpusim::gpu {

struct RopParams {
    uint32_t pixels_per_clock = 8;  // colour writes and depth tests
    uint32_t blend_pixels_per_clock = 4;
    uint32_t queue_depth = 16;     // shaded warps waiting in its input queue
    uint32_t warps_in_flight = 4;  // warps whose memory may be outstanding at once
};

}  // namespace gpusim::gpu
