#pragma once

// The functional GPU: executes the command stream with no notion of time.
// Draws go through vertex fetch, the shader cores (vertex), primitive
// assembly, clipping and culling, the rasterizer, hierarchical and early Z,
// the shader cores (fragment) with the texture unit, and the ROP. The
// SystemC model runs these same stages; this class is the reference and
// the fast "functional" fidelity level.

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <vector>

#include "func/counters.hpp"
#include "func/geometry.hpp"
#include "func/memory.hpp"
#include "func/png.hpp"
#include "func/raster.hpp"
#include "func/rop.hpp"
#include "func/texture_unit.hpp"
#include "gcs/registers.hpp"
#include "gcs/stream.hpp"
#include "isa/interpreter.hpp"
#include "shader/lower.hpp"

namespace gpusim::func {

struct PipelineConfig {
    uint32_t warp_width = 32;
    uint32_t subpixel_bits = 8;
    float guard_band = 8.0f;         // x/y clipping beyond this many w
    uint32_t vertex_cache = 32;      // post-transform cache entries (FIFO)
    uint32_t fragment_batch = 16384; // quads rasterized before they are shaded
};

struct DrawRecord {
    uint64_t call_no = 0;
    uint32_t frame = 0;
    uint32_t program = 0;
    uint32_t mode = 0, count = 0, instances = 1;
    bool early_z = false;
    Counters counters;
};

struct FrameRecord {
    uint32_t index = 0;
    uint64_t present_call = 0;
    uint32_t width = 0, height = 0;
    size_t first_draw = 0, num_draws = 0;
    Counters totals;  // draws and clears of the frame
};

// Receives each presented frame.
class FrameSink {
public:
    virtual ~FrameSink() = default;
    virtual void frame(uint32_t index, const Image& img) = 0;
};

// Compiled programs, shared by every GPU instance in the process: a program
// is compiled once however many times it is defined.
class ProgramCache {
public:
    static const shader::NativeProgram& get(const gcs::ProgramPkt& p);
};

class FunctionalGpu : public gcs::PacketSink {
public:
    explicit FunctionalGpu(const PipelineConfig& cfg, FrameSink* frames = nullptr);
    ~FunctionalGpu() override;

    void packet(gcs::Packet&& p) override;

    const std::vector<DrawRecord>& draws() const { return draws_; }
    const std::vector<FrameRecord>& frames() const { return frames_; }
    const Counters& totals() const { return totals_; }
    GpuMemory& memory() { return mem_; }
    const gcs::RegisterFile& registers() const { return regs_; }

    // The early-Z decision, in one place: depth and stencil are tested
    // before shading when the fragment shader cannot change their outcome
    // (it neither discards nor writes depth) and alpha-to-coverage is off.
    static bool use_early_z(const isa::Program& fs, const gcs::RegisterFile& regs);

private:
    void draw(const gcs::DrawPkt& d);
    void clear(const gcs::ClearPkt& c);
    void present(const gcs::PresentPkt& p);
    void shade_vertices(const isa::Program& vs, const std::vector<std::pair<uint32_t, uint32_t>>& batch,
                        uint32_t instance, Counters& c);
    void fetch_attribute(uint32_t attrib, uint32_t index, uint32_t instance, uint32_t out[4], bool integer, Counters& c);
    void shade_fragments(const isa::Program& fs, bool early_z, bool poly_offset, Counters& c);
    void account_shader(const isa::ExecStats& s, bool vertex, Counters& c);

    PipelineConfig cfg_;
    FrameSink* frame_sink_;
    GpuMemory mem_;
    gcs::RegisterFile regs_ = gcs::default_registers();
    std::map<uint32_t, const shader::NativeProgram*> programs_;
    gcs::RenderTargetsPkt targets_;
    TextureUnit tex_;
    Rop rop_;
    Clipper clipper_;
    Rasterizer raster_;
    VertexStore vstore_;
    isa::Warp warp_;
    const uint8_t* uniforms_ = nullptr;
    uint32_t uniform_bytes_ = 0;

    std::vector<RasterPrim> prims_;
    std::vector<Quad> quads_;

    std::vector<DrawRecord> draws_;
    std::vector<FrameRecord> frames_;
    Counters frame_counters_, totals_;
    size_t frame_first_draw_ = 0;
    uint32_t frame_index_ = 0;
};

}  // namespace gpusim::func
