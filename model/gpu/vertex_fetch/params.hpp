#pragma once

#include <cstdint>

#include "gpu/cache/params.hpp"

namespace gpusim::gpu {

struct VertexFetchParams {
    uint32_t attributes_per_clock = 4;
    uint32_t batches_in_flight = 4;  // batches whose attribute fetches may overlap
    CacheParams l1;                  // the vertex and index L1
};

}  // namespace gpusim::gpu
