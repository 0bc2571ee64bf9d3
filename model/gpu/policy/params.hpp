#pragma once

// What the draw policies (gpu/policy) are told by the config.

#include <cstdint>

namespace gpusim::gpu {

// Adaptive: a draw runs approximate unless the last draw of its kind showed
// an indicator that approximate timing goes wrong.
struct AdaptiveParams {
    double dram_utilisation = 0.3;  // DRAM buses busier than this
    double mshr_stall = 0.2;        // or the L2 out of MSHRs for more of the draw's time
    double row_conflicts = 1.0;     // or (run detailed) a higher row-conflict rate (1: never)
    double latency = 1.5;  // or (run detailed) reads slower than this many unloaded row misses
};

}  // namespace gpusim::gpu
