#pragma once

// The output merger's functional core: scissor, stencil and depth tests
// with their updates, blending, colour masks, and clears (OpenGL ES 3.2
// chapter 15 "Per-Fragment Operations"). It also keeps a hierarchical-Z
// buffer (the farthest depth of each 8x8 tile) that lets whole quads be
// rejected before shading; it is conservative, so it never changes a result.

#include <array>
#include <cstdint>
#include <unordered_map>
#include <vector>

#include "func/memory.hpp"
#include "func/texel.hpp"
#include "gcs/packets.hpp"
#include "gcs/registers.hpp"

namespace gpusim::func {

struct StencilFace {
    uint32_t func, ref, value_mask, write_mask, fail, zfail, zpass;
};

struct RopState {
    bool depth_test = false;
    uint32_t depth_func = 0x0201;
    bool depth_write = true;
    bool stencil_test = false;
    StencilFace front{}, back{};
    bool blend = false;
    uint32_t src_rgb = 1, dst_rgb = 0, src_a = 1, dst_a = 0, eq_rgb = 0x8006, eq_a = 0x8006;
    RGBA blend_color{0, 0, 0, 0};
    uint32_t logic_op = 0;  // REG_LOGIC_OP: 0, or the GL operation
    uint32_t color_mask = 0xf;
    bool framebuffer_srgb = false;  // GL_FRAMEBUFFER_SRGB
    bool scissor = false;
    int32_t sc_x = 0, sc_y = 0, sc_w = 0, sc_h = 0;
    gcs::SurfaceDesc color, depth, stencil;
    // Colour targets 1 .. 3 (MORE_COLOR_TARGETS); `color` is target 0.
    std::array<gcs::SurfaceDesc, gcs::kMaxColorTargets - 1> more_color{};
    const gcs::SurfaceDesc& target(uint32_t t) const { return t == 0 ? color : more_color[t - 1]; }

    static RopState from(const gcs::RegisterFile& regs, const gcs::RenderTargetsPkt& rt);
};

struct RopCounters {
    uint64_t depth_pass = 0, depth_fail = 0;
    uint64_t depth_ties = 0;  // depth tests whose fragment depth equalled the stored one
    uint64_t stencil_pass = 0, stencil_fail = 0;
    uint64_t pixels_written = 0;  // colour writes
    uint64_t blended = 0;
    uint64_t hiz_tests = 0, hiz_rejects = 0;  // quads
    uint64_t clears = 0, cleared_pixels = 0;
    void add(const RopCounters& o);
};

// The hierarchical Z of every depth surface, by address: GPU state shared
// by every draw's ROP state (a draw's ROP keeps its own blend, test and
// target state; what it learns of a depth buffer is the GPU's).
struct HiZTiles {
    uint32_t tiles_x = 0, tiles_y = 0;
    std::vector<float> zmin, zmax;
    std::vector<uint8_t> dirty;
};
using HiZStore = std::unordered_map<uint64_t, HiZTiles>;

class Rop {
  public:
    Rop(GpuMemory& mem, HiZStore& hiz) : mem_(mem), hiz_(hiz) {}

    void set_state(const RopState& s);
    const RopState& state() const { return st_; }
    // The layer of layered targets that later tests and writes go to (GL 4.6
    // §9.8); a target with fewer layers takes none of them. set_state
    // selects layer 0.
    void select_layer(uint32_t layer);
    uint32_t layer() const { return layer_; }

    // Whether stencil and depth could make a fragment fail at all (if not,
    // the tests are skipped).
    bool tests_enabled() const {
        return (st_.depth_test && depth0_) || (st_.stencil_test && stencil0_);
    }
    // The stencil and depth tests for one pixel, with their buffer updates.
    // `z` is the fragment's window depth (polygon offset already added).
    bool depth_stencil(int32_t x, int32_t y, float z, bool front);
    // Blends (if enabled) and writes one pixel's colour through the mask,
    // into colour target `target` (fragment output location `target`).
    // False when nothing is written: no such target, or every channel masked.
    bool write_color(int32_t x, int32_t y, const RGBA& c, uint32_t target = 0);
    bool has_target(uint32_t t) const { return t < gcs::kMaxColorTargets && color0_[t] != nullptr; }
    // Hierarchical Z: false when every pixel of the quad at (x, y) with the
    // given nearest depth is sure to fail the depth test.
    bool hiz_may_pass(int32_t x, int32_t y, float zmin, float zmax);

    // Every layer of layered targets is cleared (GL 4.6 §9.8).
    void clear(uint32_t mask, const RGBA& color, float depth, uint32_t stencil);
    // Tells the hierarchical Z that a surface was written some other way.
    void invalidate(uint64_t address);
    // A copy that only writes colour never looks the hierarchical Z up (the
    // map is shared: another thread's ROP may be adding to it).
    void detach_hiz() {
        hiz_detached_ = true;
        cur_hiz_ = nullptr;
    }
    bool in_scissor(int32_t x, int32_t y) const {
        return !st_.scissor || (x >= st_.sc_x && x < st_.sc_x + st_.sc_w && y >= st_.sc_y &&
                                y < st_.sc_y + st_.sc_h);
    }

    const RopCounters& counters() const { return counters_; }
    void reset_counters() { counters_ = {}; }
    void add_counters(const RopCounters& c) { counters_.add(c); }

  private:
    using HiZ = HiZTiles;
    HiZ* hiz();
    void refresh_tile(HiZ& h, uint32_t tx, uint32_t ty);
    // Blends `src` onto `dst` into `out` (which may be `src`); `fixed`: the
    // target is fixed-point, so the source and constant colours clamp.
    void blend(const float* src, const float* dst, bool fixed, float* out) const;
    void clear_layer(uint32_t mask, const RGBA& color, float depth, uint32_t stencil);

    GpuMemory& mem_;
    RopState st_;
    // The selected layer's bytes (nullptr: no such target or layer), and
    // every layer's from layer 0.
    std::array<uint8_t*, gcs::kMaxColorTargets> color_{};
    uint8_t* depth_ = nullptr;
    uint8_t* stencil_ = nullptr;
    std::array<uint8_t*, gcs::kMaxColorTargets> color0_{};
    uint8_t* depth0_ = nullptr;
    uint8_t* stencil0_ = nullptr;
    uint32_t layer_ = 0;
    uint64_t depth_address_ = 0;  // the selected layer's, which keys its hierarchical Z
    std::array<gcs::SurfaceLayout, gcs::kMaxColorTargets> color_layout_;
    gcs::SurfaceLayout depth_layout_, stencil_layout_;
    HiZStore& hiz_;
    HiZ* cur_hiz_ = nullptr;
    bool hiz_detached_ = false;
    RopCounters counters_;
};

}  // namespace gpusim::func
