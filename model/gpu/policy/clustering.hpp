#pragma once

// Sampling: simulate some frames or draws in detail and extrapolate the
// rest (plain C++, no SystemC).
//
// Frame sampling, after MEGsim: a cheap pass through the driver measures
// each frame (draws, vertices, primitives, clears, bytes uploaded, program
// and render-target changes), k-means groups frames with like measures, and
// the frame nearest each cluster's centre is simulated for all of them.
// Draw sampling, after Intel's 3D workload subsetting: draws with the same
// program, primitive mode and count, instances and render targets form a
// cluster; its first draw is simulated and the others run functionally and
// take its figures scaled by their own functional work.

#include <cstdint>
#include <string>
#include <vector>

#include "gcs/stream.hpp"

namespace gpusim::gpu {

// Per-frame measures from the command stream alone (no shading).
class FrameFeatures final : public gcs::PacketSink {
  public:
    static constexpr size_t kCount = 8;
    void packet(gcs::Packet&& p) override { observe(p); }
    void observe(const gcs::Packet& p);
    // One row per presented frame.
    const std::vector<std::vector<double>>& frames() const { return frames_; }
    static const char* name(size_t i);
    // Whether any program's shaders declare a sampler: the GPU builds texture
    // units only for a trace that can use them.
    bool samples_textures() const { return samples_textures_; }
    // Whether any draw draws patches: only then is a tessellator built.
    bool draws_patches() const { return draws_patches_; }
    // Whether any program has a geometry shader: only then is the geometry
    // front end built.
    bool uses_geometry() const { return uses_geometry_; }
    // By gcs::Format: whether some texture bound for a draw has it.
    const std::vector<bool>& texture_formats() const { return texture_formats_; }

  private:
    std::vector<double> cur_ = std::vector<double>(kCount, 0.0);
    std::vector<std::vector<double>> frames_;
    uint32_t program_ = 0, last_program_ = ~0u;
    bool samples_textures_ = false;
    bool draws_patches_ = false;
    bool uses_geometry_ = false;
    std::vector<bool> texture_formats_ = std::vector<bool>(size_t(gcs::Format::Count), false);
};

struct FrameClusters {
    std::vector<int64_t>
        representative;  // per frame: the frame simulated for it (itself for representatives)
    std::vector<size_t> representatives;  // sorted
    double estimated_error = 0;  // relative, from the spread of the measures within clusters
};

// k-means (deterministic: farthest-point seeding from frame 0, then Lloyd
// iterations) on log-scaled, standardised measures. k is clamped to the
// number of frames; k == frames makes every frame its own representative.
FrameClusters cluster_frames(const std::vector<std::vector<double>>& features, size_t k);

// The work of a draw from its functional counters, for scaling a cluster
// representative's timing to another member.
double draw_work(uint64_t vs_lane_instructions, uint64_t ps_lane_instructions, uint64_t texels,
                 uint64_t pixels_written, uint64_t rs_quads);

}  // namespace gpusim::gpu
