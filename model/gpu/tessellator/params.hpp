#pragma once

#include <cstdint>

namespace gpusim::gpu {

struct TessellatorParams {
    double points_per_clock = 1.0;      // domain points generated
    double primitives_per_clock = 1.0;  // primitives emitted
    uint32_t patch_buffer = 16;         // output patches of control warps in flight or waiting
    uint32_t output_buffer = 256;       // primitives waiting for primitive assembly
};

}  // namespace gpusim::gpu
