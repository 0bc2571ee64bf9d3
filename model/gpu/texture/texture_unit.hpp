#pragma once

// A shader core's texture unit in the timing model: the filtering pipeline
// (texels per clock, so trilinear's eight texels take twice bilinear's
// four and an anisotropic lookup of N probes N times one probe), its
// latency, and the texture L1 the texel lines go through (its `memory` port
// reaches the L2). The texels and their addresses come from the functional
// texture unit, recorded in the warp's trace in the tiled layout.

#include <array>

#include "gpu/cache/cache_module.hpp"
#include "gpu/texture/params.hpp"
#include "isa/interpreter.hpp"

namespace gpusim::gpu {

#define GPUSIM_TEXTURE_MODE_STATS(X)                        \
    X(texels, "texels", "texels read")                      \
    X(probes, "probes", "bilinear or point probes taken")   \
    X(lines, "lines", "texture L1 lines requested")         \
    X(l1_hits, "lines", "lines that hit in the texture L1") \
    X(l1_misses, "lines", "lines that missed in the texture L1 (fetched from the L2)")
struct TextureModeStats {
    GPUSIM_STATS(GPUSIM_TEXTURE_MODE_STATS)
};

struct TextureUnitStats {
    std::array<TextureModeStats, 4> mode;  // "NAME.MODE.*", by func::FilterMode
    BlockTime<NoStall> time;               // busy: the filtering pipeline was working
};

class TextureUnit : public sc_core::sc_module, public MemSink {
  public:
    TextureUnit(sc_core::sc_module_name name, Context& ctx, const TextureUnitParams& p,
                MemSink* owner);

    // Starts texture instruction `tex` of a warp's trace at time `at`; the
    // owner's mem_response(tag) follows when its results are ready.
    void issue(const isa::WarpTrace& trace, uint32_t tex, Tick at, uint64_t tag,
               DrawBusy* draw = nullptr);
    void mem_response(uint64_t op, Tick at) override;
    uint32_t line_shift() const { return line_shift_; }
    CacheModule& l1() { return l1_; }
    const CacheModule& l1() const { return l1_; }
    const TextureUnitStats& stats() const { return st_; }

  private:
    struct Op {
        uint64_t tag = 0;
        uint32_t outstanding = 0;
        Tick ready = 0;
    };
    Context& ctx_;
    MemSink* owner_;
    uint32_t rate_, latency_, line_shift_;
    CacheModule l1_;
    std::vector<Op> ops_;
    std::vector<uint32_t> free_;
    Tick pipe_free_ = 0;
    TextureUnitStats st_;
};

}  // namespace gpusim::gpu
