#pragma once

// A cache block's parameters (the texture L1s, the vertex L1, the ROP
// colour and depth caches and the L2), built by config::build.

#include <cstdint>

#include "gcs/packets.hpp"
#include "mem/cache.hpp"

namespace gpusim::gpu {

struct CacheParams {
    mem::CacheGeometry geometry;
    uint32_t latency = 1;  // core cycles, hit
    uint32_t ports = 1;    // lookups per cycle
    uint32_t mshrs = 16;
    // Whose lines these are: the client a write-back from a single-client
    // cache is counted for, and whether the per-filter-mode fill counters exist.
    gcs::Client owner = gcs::Client::Other;
};

}  // namespace gpusim::gpu
