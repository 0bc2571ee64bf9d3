#pragma once

// The functional model's parameters: what decides the frames it draws (the
// timing model's parameters never do), and the host threads it runs on
// (which decide nothing but its speed).

#include <cstdint>

namespace gpusim::func {

// How anisotropic lookups are filtered: Heckbert's elliptical weighted
// average over the footprint (what Mesa's softpipe and llvmpipe do, so the
// reference frames' method), or up to max-anisotropy trilinear probes along
// the footprint's major axis (how GPUs approximate it).
enum class AnisoFilter : uint8_t { Ewa, Probes };

struct PipelineConfig {
    uint32_t warp_width = 32;
    uint32_t subpixel_bits = 8;
    float guard_band = 8.0f;     // x/y clipping beyond this many w
    uint32_t vertex_cache = 32;  // post-transform cache entries (FIFO)
    // Host threads for a draw's vertex batches and fragment warps (the
    // functional level; `gpusim run --threads`). The frames and every counter
    // are the same at any count.
    uint32_t threads = 1;
    AnisoFilter aniso = AnisoFilter::Ewa;
};

}  // namespace gpusim::func
