#pragma once

#include <cstdint>

#include "config/choice.hpp"

namespace gpusim::gpu {

struct ShaderCoreParams {
    uint32_t warp_width = 32;
    uint32_t warps = 32;  // warp slots
    uint32_t registers = 65536;
    uint32_t issue_width = 1;
    config::Scheduler scheduler = config::Scheduler::Gto;
    uint32_t alu_latency = 4, alu_lanes = 32;
    uint32_t sfu_latency = 16, sfu_lanes = 8;
    uint32_t interp_latency = 8, interp_lanes = 16;
    uint32_t branch_latency = 2, uniform_latency = 8, local_latency = 20;
    uint32_t warp_launch_cycles = 4;
    uint32_t quantum_cycles = 64;  // how far it may run ahead of simulated time
    uint32_t queue_depth = 16;     // warp jobs waiting in its input queue
};

}  // namespace gpusim::gpu
