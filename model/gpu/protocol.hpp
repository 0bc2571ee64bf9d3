#pragma once

// The payloads that flow between the GPU's blocks, and the per-draw state
// the blocks share. Blocks depend on these, not on each other.

#include <algorithm>
#include <ostream>
#include <vector>

#include "func/pipeline.hpp"
#include "gpu/sim.hpp"

namespace gpusim::gpu {

// A draw in flight. The command processor owns it; the blocks of the
// pipeline report their progress here.
struct DrawState {
    func::DrawRun* run = nullptr;
    uint64_t index = 0;
    std::vector<uint32_t> batch_max_id;  // per vertex batch, the largest vertex id in it
    std::vector<uint8_t> batch_done;
    size_t done_prefix = 0;       // batches 0 .. done_prefix-1 are shaded
    uint64_t fragment_warps = 0;  // sent to the cores
    uint64_t warps_retired = 0;   // left the ROP
    bool raster_done = false;
    // Tessellated draws: the control warps shaded; the evaluation batches
    // (as the tessellator makes them) and which are shaded; primitives the
    // tessellator has made and primitive assembly has taken.
    bool tessellated = false;
    std::vector<uint8_t> control_done;
    std::vector<uint32_t> domain_max_id;
    std::vector<uint8_t> domain_done;
    size_t domain_prefix = 0;
    size_t prims_taken = 0;
    bool tess_done = false;

    // Whether every vertex up to `id` is shaded: batches hold ids in order,
    // and a prefix of them is done. Vertex shader batches, and evaluation
    // batches of a tessellated draw.
    static bool ready(const std::vector<uint32_t>& max_id, size_t done, uint32_t id) {
        return done > size_t(std::lower_bound(max_id.begin(), max_id.end(), id) - max_id.begin());
    }
    bool vertex_ready(uint32_t id) const { return ready(batch_max_id, done_prefix, id); }
    bool domain_ready(uint32_t id) const { return ready(domain_max_id, domain_prefix, id); }
};

struct WarpJob {
    enum Kind : uint8_t { Vertex, Fragment, Control, Evaluation, Stop } kind = Stop;
    DrawState* draw = nullptr;
    size_t batch = 0;                         // vertex and evaluation batch, control warp
    func::FragmentWarp* fragments = nullptr;  // fragment (the ROP deletes it)
};
inline std::ostream& operator<<(std::ostream& o, const WarpJob& j) {
    return o << "warp job " << int(j.kind);
}

// What primitive assembly found for one primitive, for the rasterizer to
// charge: the functional work is already done (and its quads queued in
// the DrawRun).
struct PrimWork {
    DrawState* draw = nullptr;
    bool end = false;
    uint32_t triangles = 0, tiles = 0, quads = 0, hiz_tests = 0, early_tests = 0;
    size_t quads_ready = 0;             // cumulative quads past the early tests after it
    std::vector<uint64_t> depth_lines;  // depth lines the early tests touched
};
inline std::ostream& operator<<(std::ostream& o, const PrimWork& p) {
    return o << "primitive work";
}

struct DrawJob {
    DrawState* draw = nullptr;
};
inline std::ostream& operator<<(std::ostream& o, const DrawJob&) {
    return o << "draw job";
}

struct FragmentDone {
    DrawState* draw = nullptr;
    func::FragmentWarp* warp = nullptr;
};
inline std::ostream& operator<<(std::ostream& o, const FragmentDone&) {
    return o << "shaded warp";
}

// A command buffer in GPU memory, handed from the host to the command processor.
struct Submission {
    uint64_t address = 0, bytes = 0;
    bool end = false;  // the host has no more work
};
inline std::ostream& operator<<(std::ostream& o, const Submission& s) {
    return o << "submission of " << s.bytes << " bytes";
}

// The cache line (address / line size) of each pixel of a surface.
struct SurfaceLines {
    uint64_t base = 0;
    gcs::SurfaceLayout layout;
    uint32_t shift = 6;
    bool valid = false;
    SurfaceLines() = default;
    SurfaceLines(const gcs::SurfaceDesc& s, uint32_t line_shift)
        : base(s.address),
          layout(s.valid() ? s.layout() : gcs::SurfaceLayout()),
          shift(line_shift),
          valid(s.valid()) {}
    uint64_t line(int32_t x, int32_t y) const {
        return (base + layout.offset(uint32_t(x), uint32_t(y))) >> shift;
    }
};

}  // namespace gpusim::gpu
