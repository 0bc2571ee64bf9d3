#pragma once

// Functional execution of one warp: plain C++, no SystemC. Registers are
// stored structure-of-arrays (register r of lane l at regs[r * width + l]),
// so each instruction is a loop over lanes the compiler can vectorise.

#include <array>
#include <cstdint>
#include <vector>

#include "isa/isa.hpp"

namespace gpusim::isa {

inline constexpr uint32_t kMaxWarpWidth = 64;

// Answers TEX and TXS for a warp (the texture unit, or a reference sampler
// in tests).
class TextureSampler {
  public:
    virtual ~TextureSampler() = default;
    struct Request {
        const TexOperands* op = nullptr;
        uint32_t width = 0;          // lanes in the warp
        uint64_t mask = 0;           // lanes that want a result
        bool quads = false;          // lanes 4q..4q+3 form 2x2 quads (fragment shading)
        const float* coord[4] = {};  // coord[c][lane]
        const float* extra[8] = {};  // extra[k][lane], see TexOperands
        uint32_t num_coords = 0, num_extra = 0;
    };
    // Writes out[c][lane] for the lanes in r.mask.
    virtual void sample(const Request& r, float* const out[4]) = 0;
    // Width, height and depth (an array's layers) of level `lod` of the
    // texture at `slot`.
    virtual void size(uint32_t slot, int32_t lod, uint32_t out[3]) = 0;
    // The levels a lookup of the texture at `slot` can reach, from its base
    // level (GLSL 4.60 §8.9.1 textureQueryLevels; 0 when incomplete).
    virtual uint32_t levels(uint32_t slot) = 0;
};

// Supplies interpolated fragment inputs (IPA).
class Interpolator {
  public:
    virtual ~Interpolator() = default;
    // Writes out[lane] for the lanes in mask: input slot (location * 4 +
    // component) interpolated with mode (kInterpFlat / kInterpLinear / 0, with kInterpCentroid).
    virtual void interpolate(uint32_t slot, uint8_t mode, uint64_t mask, float* out) = 0;
    // The same at the pixel centre + (dx[lane], dy[lane]) pixels (IPAO), or at
    // sample sample[lane] of the pixel (IPAS; the centre when single-sampled).
    // Interpolators without primitive geometry cannot, and say so.
    virtual void interpolate_at_offset(uint32_t slot, uint8_t mode, uint64_t mask, const float* dx,
                                       const float* dy, float* out);
    virtual void interpolate_at_sample(uint32_t slot, uint8_t mode, uint64_t mask,
                                       const uint32_t* sample, float* out);
};

struct ExecStats {
    InstrMix warp_instructions;      // instructions issued, by class
    uint64_t lane_instructions = 0;  // instructions times active lanes
    void add(const ExecStats& o) {
        for (size_t c = 0; c < kNumClasses; ++c)
            warp_instructions.by_class[c] += o.warp_instructions.by_class[c];
        lane_instructions += o.lane_instructions;
    }
};

// What a warp executed, in order, for the timing model: every instruction
// issued (its index in the program, which gives its class and registers)
// with its active-lane count, and for each texture instruction the cache
// lines its texels came from.
struct WarpTrace {
    struct Op {
        uint32_t pc;
        uint32_t tex;  // TEX/TXS: index into `tex`
        uint8_t lanes;
    };
    struct Tex {
        uint32_t lines_begin, lines_end;  // into `lines`
        uint32_t texels;
        std::array<uint32_t, 4> mode_texels;  // by filter mode (func::FilterMode)
        std::array<uint32_t, 4> mode_probes;
        uint8_t format;  // the texel format (gcs::Format) of the texture sampled
    };
    std::vector<Op> ops;
    std::vector<Tex> tex;
    std::vector<uint64_t> lines;  // line numbers (address >> line_shift)
    uint32_t line_shift = 6;
    uint64_t texels = 0;  // running count, bumped by the texture unit
    uint8_t format = 0;   // set by the texture unit for the open instruction
    std::array<uint64_t, 4> mode_texels{}, mode_probes{};  // running, by filter mode

    void clear() {
        ops.clear();
        tex.clear();
        lines.clear();
        texels = 0;
        mode_texels = {};
        mode_probes = {};
    }
    // Called by the texture unit for every texel it reads.
    void texel(uint64_t address) {
        ++texels;
        const uint64_t line = address >> line_shift;
        if (lines.size() > open_begin && lines.back() == line) return;
        lines.push_back(line);
    }
    void begin_tex() {
        open_begin = static_cast<uint32_t>(lines.size());
        open_texels = texels;
        open_mode_texels = mode_texels;
        open_mode_probes = mode_probes;
    }
    uint32_t end_tex();  // sorts out duplicate lines; returns the Tex index
  private:
    uint32_t open_begin = 0;
    uint64_t open_texels = 0;
    std::array<uint64_t, 4> open_mode_texels{}, open_mode_probes{};
};

// The state of one warp's execution.
struct Warp {
    uint32_t width = 32;
    uint64_t lanes = 0;    // lanes holding work
    uint64_t helpers = 0;  // of those, helper lanes (run for derivatives; results unused)
    bool quads = false;
    std::vector<uint32_t> regs;
    const uint8_t* uniforms = nullptr;  // the default uniform block
    uint32_t uniform_bytes = 0;
    // Named uniform blocks: LDU of block b reads blocks[b] (nullptr: zeros).
    std::array<const uint8_t*, 8> blocks{};
    std::array<uint32_t, 8> block_bytes{};
    // Tessellation stages: each lane's patch memory (kPatchDwords dwords;
    // lanes of one patch share it), or nullptr.
    std::array<const uint32_t*, kMaxWarpWidth> patch_in{};
    std::array<uint32_t*, kMaxWarpWidth> patch_out{};
    uint32_t patch_in_dwords = kPatchDwords;  // the size of each lane's patch input
    // Geometry shaders: where each lane's EMITs go (nullptr: dropped).
    std::array<GeometryOut*, kMaxWarpWidth> geom_out{};
    TextureSampler* sampler = nullptr;
    Interpolator* interp = nullptr;
    // After run(): lanes that executed KILL.
    uint64_t killed = 0;
    ExecStats stats;
    WarpTrace* trace = nullptr;  // recorded when set

    // Sizes the register file for `p` and loads its constants.
    void prepare(const Program& p, uint32_t warp_width);
    uint32_t* reg(uint32_t r) { return regs.data() + size_t(r) * width; }
    float* freg(uint32_t r) { return reinterpret_cast<float*>(reg(r)); }
    const uint32_t* reg(uint32_t r) const { return regs.data() + size_t(r) * width; }
};

// Runs `p` on the warp. Throws Error if a loop does not terminate within
// the iteration limit.
void run(const Program& p, Warp& w);

inline constexpr uint64_t kMaxLoopIterations = 1u << 20;

}  // namespace gpusim::isa
