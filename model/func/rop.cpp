#include "func/rop.hpp"

#include <GLES3/gl32.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>

namespace gpusim::func {

void RopCounters::add(const RopCounters& o) {
    depth_pass += o.depth_pass;
    depth_fail += o.depth_fail;
    depth_ties += o.depth_ties;
    stencil_pass += o.stencil_pass;
    stencil_fail += o.stencil_fail;
    pixels_written += o.pixels_written;
    blended += o.blended;
    hiz_tests += o.hiz_tests;
    hiz_rejects += o.hiz_rejects;
    clears += o.clears;
    cleared_pixels += o.cleared_pixels;
}

RopState RopState::from(const gcs::RegisterFile& r, const gcs::RenderTargetsPkt& rt) {
    using namespace gcs;
    RopState s;
    s.depth_test = r[REG_DEPTH_TEST_ENABLE] != 0;
    s.depth_func = r[REG_DEPTH_FUNC];
    s.depth_write = r[REG_DEPTH_WRITE] != 0;
    s.stencil_test = r[REG_STENCIL_TEST_ENABLE] != 0;
    auto face = [&](uint32_t first) {
        return StencilFace{r[first],     r[first + 1], r[first + 2], r[first + 3],
                           r[first + 4], r[first + 5], r[first + 6]};
    };
    s.front = face(REG_STENCIL_FRONT_FUNC);
    s.back = face(REG_STENCIL_BACK_FUNC);
    s.blend = r[REG_BLEND_ENABLE] != 0;
    s.src_rgb = r[REG_BLEND_SRC_RGB];
    s.dst_rgb = r[REG_BLEND_DST_RGB];
    s.src_a = r[REG_BLEND_SRC_ALPHA];
    s.dst_a = r[REG_BLEND_DST_ALPHA];
    s.eq_rgb = r[REG_BLEND_EQ_RGB];
    s.eq_a = r[REG_BLEND_EQ_ALPHA];
    s.blend_color = {bits_f32(r[REG_BLEND_COLOR_R]), bits_f32(r[REG_BLEND_COLOR_G]),
                     bits_f32(r[REG_BLEND_COLOR_B]), bits_f32(r[REG_BLEND_COLOR_A])};
    s.logic_op = r[REG_LOGIC_OP];
    s.color_mask = r[REG_COLOR_MASK];
    s.framebuffer_srgb = r[REG_FRAMEBUFFER_SRGB] != 0;
    s.scissor = r[REG_SCISSOR_ENABLE] != 0;
    s.sc_x = static_cast<int32_t>(r[REG_SCISSOR_X]);
    s.sc_y = static_cast<int32_t>(r[REG_SCISSOR_Y]);
    s.sc_w = static_cast<int32_t>(r[REG_SCISSOR_W]);
    s.sc_h = static_cast<int32_t>(r[REG_SCISSOR_H]);
    s.color = rt.color;
    s.depth = rt.depth;
    s.stencil = rt.stencil;
    return s;
}

void Rop::set_state(const RopState& s) {
    st_ = s;
    auto bind = [&](const gcs::SurfaceDesc& d, uint8_t*& ptr, gcs::SurfaceLayout& layout) {
        ptr = nullptr;
        if (!d.valid()) return;
        layout = d.layout();
        ptr = mem_.at(d.address, d.bytes());
    };
    for (uint32_t t = 0; t < gcs::kMaxColorTargets; ++t)
        bind(st_.target(t), color0_[t], color_layout_[t]);
    bind(st_.depth, depth0_, depth_layout_);
    bind(st_.stencil, stencil0_, stencil_layout_);
    if (depth0_ && !gcs::format_info(st_.depth.format).depth) depth0_ = nullptr;
    if (stencil0_ && !gcs::format_info(st_.stencil.format).stencil) stencil0_ = nullptr;
    layer_ = UINT32_MAX;
    select_layer(0);
}

void Rop::select_layer(uint32_t layer) {
    if (layer == layer_) return;
    layer_ = layer;
    auto pick = [&](uint8_t* base, const gcs::SurfaceDesc& d, const gcs::SurfaceLayout& l) {
        return base && layer < d.layers ? base + uint64_t(layer) * l.size_bytes() : nullptr;
    };
    for (uint32_t t = 0; t < gcs::kMaxColorTargets; ++t)
        color_[t] = pick(color0_[t], st_.target(t), color_layout_[t]);
    depth_ = pick(depth0_, st_.depth, depth_layout_);
    stencil_ = pick(stencil0_, st_.stencil, stencil_layout_);
    depth_address_ = depth_ ? st_.depth.layer_address(layer) : 0;
    cur_hiz_ = depth_ && !hiz_detached_ ? hiz() : nullptr;
}

namespace {

// A depth or stencil comparison: integer depth and stencil values, or float
// depth (DEPTH32F).
template <typename T>
bool test(uint32_t func, T a, T b) {
    switch (func) {
        case GL_NEVER:
            return false;
        case GL_LESS:
            return a < b;
        case GL_EQUAL:
            return a == b;
        case GL_LEQUAL:
            return a <= b;
        case GL_GREATER:
            return a > b;
        case GL_NOTEQUAL:
            return a != b;
        case GL_GEQUAL:
            return a >= b;
        default:
            return true;
    }
}

uint8_t stencil_op(uint32_t op, uint8_t s, uint8_t ref) {
    switch (op) {
        case GL_ZERO:
            return 0;
        case GL_REPLACE:
            return ref;
        case GL_INCR:
            return s == 255 ? 255 : uint8_t(s + 1);
        case GL_DECR:
            return s == 0 ? 0 : uint8_t(s - 1);
        case GL_INVERT:
            return uint8_t(~s);
        case GL_INCR_WRAP:
            return uint8_t(s + 1);
        case GL_DECR_WRAP:
            return uint8_t(s - 1);
        default:
            return s;  // GL_KEEP
    }
}

// Depth as the integer the buffer stores, for exact comparisons.
uint32_t depth_bits(gcs::Format f, float z) {
    z = std::clamp(z, 0.0f, 1.0f);
    if (f == gcs::Format::D16) return static_cast<uint32_t>(std::lrint(z * 65535.0f));
    return static_cast<uint32_t>(std::lrint(double(z) * 16777215.0));
}

// The blend factors of channels [c0, c1) (the colour, 0 .. 3, or alpha,
// 3 .. 4): one switch a group, not one a channel.
inline void factors(uint32_t f, size_t c0, size_t c1, const float* s, const float* d,
                    const float* k, float* out) {
    auto fill = [&](auto value) {
        for (size_t c = c0; c < c1; ++c) out[c] = value(c);
    };
    switch (f) {
        case GL_ZERO:
            return fill([](size_t) { return 0.0f; });
        case GL_ONE:
            return fill([](size_t) { return 1.0f; });
        case GL_SRC_COLOR:
            return fill([&](size_t c) { return s[c]; });
        case GL_ONE_MINUS_SRC_COLOR:
            return fill([&](size_t c) { return 1.0f - s[c]; });
        case GL_DST_COLOR:
            return fill([&](size_t c) { return d[c]; });
        case GL_ONE_MINUS_DST_COLOR:
            return fill([&](size_t c) { return 1.0f - d[c]; });
        case GL_SRC_ALPHA:
            return fill([&](size_t) { return s[3]; });
        case GL_ONE_MINUS_SRC_ALPHA:
            return fill([&](size_t) { return 1.0f - s[3]; });
        case GL_DST_ALPHA:
            return fill([&](size_t) { return d[3]; });
        case GL_ONE_MINUS_DST_ALPHA:
            return fill([&](size_t) { return 1.0f - d[3]; });
        case GL_CONSTANT_COLOR:
            return fill([&](size_t c) { return k[c]; });
        case GL_ONE_MINUS_CONSTANT_COLOR:
            return fill([&](size_t c) { return 1.0f - k[c]; });
        case GL_CONSTANT_ALPHA:
            return fill([&](size_t) { return k[3]; });
        case GL_ONE_MINUS_CONSTANT_ALPHA:
            return fill([&](size_t) { return 1.0f - k[3]; });
        case GL_SRC_ALPHA_SATURATE:
            return fill([&](size_t c) { return c == 3 ? 1.0f : std::min(s[3], 1.0f - d[3]); });
        default:
            return fill([](size_t) { return 0.0f; });
    }
}

// The blend equation on channels [c0, c1).
inline void equation(uint32_t eq, size_t c0, size_t c1, const float* s, const float* fs,
                     const float* d, const float* fd, float* out) {
    auto fill = [&](auto value) {
        for (size_t c = c0; c < c1; ++c) out[c] = value(c);
    };
    switch (eq) {
        case GL_FUNC_SUBTRACT:
            return fill([&](size_t c) { return s[c] * fs[c] - d[c] * fd[c]; });
        case GL_FUNC_REVERSE_SUBTRACT:
            return fill([&](size_t c) { return d[c] * fd[c] - s[c] * fs[c]; });
        case GL_MIN:
            return fill([&](size_t c) { return std::min(s[c], d[c]); });
        case GL_MAX:
            return fill([&](size_t c) { return std::max(s[c], d[c]); });
        default:  // GL_FUNC_ADD
            return fill([&](size_t c) { return s[c] * fs[c] + d[c] * fd[c]; });
    }
}

}  // namespace

bool Rop::depth_stencil(int32_t x, int32_t y, float z, bool front) {
    const bool do_stencil = st_.stencil_test && stencil_;
    const bool do_depth = st_.depth_test && depth_;
    if (!do_stencil && !do_depth) return true;
    const StencilFace& sf = front ? st_.front : st_.back;
    uint8_t* sp =
        do_stencil ? stencil_ + stencil_layout_.offset(uint32_t(x), uint32_t(y)) : nullptr;
    uint8_t* dp = depth_ ? depth_ + depth_layout_.offset(uint32_t(x), uint32_t(y)) : nullptr;
    uint8_t s = sp ? read_stencil(st_.stencil.format, sp) : 0;
    const auto ref = static_cast<uint8_t>(std::min<uint32_t>(sf.ref, 255));
    auto update_stencil = [&](uint32_t op) {
        const uint8_t n = stencil_op(op, s, ref);
        const auto wm = static_cast<uint8_t>(sf.write_mask);
        write_stencil(st_.stencil.format, uint8_t((n & wm) | (s & ~wm)), sp);
    };
    if (do_stencil) {
        const uint32_t m = sf.value_mask & 0xff;
        if (!test(sf.func, ref & m, s & m)) {
            ++counters_.stencil_fail;
            update_stencil(sf.fail);
            return false;
        }
        ++counters_.stencil_pass;
    }
    bool pass = true;
    if (do_depth) {
        const gcs::Format f = st_.depth.format;
        // A tie at the buffer's precision is where z-fighting starts: which
        // surface wins is then the function's (and the draw order's) choice.
        if (f == gcs::Format::D32F) {
            const float zc = std::clamp(z, 0.0f, 1.0f), stored = read_depth(f, dp);
            pass = test(st_.depth_func, zc, stored);
            counters_.depth_ties += zc == stored;
        } else {
            const uint32_t stored =
                f == gcs::Format::D16
                    ? (uint32_t(dp[0]) | uint32_t(dp[1]) << 8)
                    : (uint32_t(dp[0]) | uint32_t(dp[1]) << 8 | uint32_t(dp[2]) << 16);
            const uint32_t zb = depth_bits(f, z);
            pass = test(st_.depth_func, zb, stored);
            counters_.depth_ties += zb == stored;
        }
        if (pass)
            ++counters_.depth_pass;
        else
            ++counters_.depth_fail;
        if (pass && st_.depth_write) {
            write_depth(f, z, dp);
            if (cur_hiz_) cur_hiz_->dirty[size_t(y / 8) * cur_hiz_->tiles_x + size_t(x / 8)] = 1;
        }
    }
    if (do_stencil) update_stencil(pass ? sf.zpass : sf.zfail);
    return pass;
}

void Rop::blend(const float* src_in, const float* dst, bool fixed, float* out) const {
    float s[4], k[4], d[4], fs[4], fd[4];
    for (size_t c = 0; c < 4; ++c) {
        s[c] = fixed ? std::clamp(src_in[c], 0.0f, 1.0f) : src_in[c];
        k[c] = fixed ? std::clamp(st_.blend_color[c], 0.0f, 1.0f) : st_.blend_color[c];
        d[c] = dst[c];
    }
    factors(st_.src_rgb, 0, 3, s, d, k, fs);
    factors(st_.dst_rgb, 0, 3, s, d, k, fd);
    factors(st_.src_a, 3, 4, s, d, k, fs);
    factors(st_.dst_a, 3, 4, s, d, k, fd);
    equation(st_.eq_rgb, 0, 3, s, fs, d, fd, out);
    equation(st_.eq_a, 3, 4, s, fs, d, fd, out);
}

namespace {

// Whether the rectangle [x0, x1) x [y0, y1) is every texel of a surface
// whose tiles hold no texel outside it: then its bytes are the surface's,
// one block, tile after tile, each tile's rows after one another.
bool covers_whole(const gcs::SurfaceLayout& l, int32_t x0, int32_t y0, int32_t x1, int32_t y1) {
    return x0 == 0 && y0 == 0 && uint32_t(x1) == l.width && uint32_t(y1) == l.height &&
           l.width % l.tile.w == 0 && l.height % l.tile.h == 0;
}

// Fills `bytes` bytes from `p` with the `n` bytes of `pattern` over and over
// (`bytes` a multiple of `n`), copying what is filled so far: a clear of a
// whole 1080p target at memset's speed, not one tile row at a time.
void fill_repeating(uint8_t* p, uint64_t bytes, const uint8_t* pattern, size_t n) {
    uint64_t done = std::min<uint64_t>(n, bytes);
    std::memcpy(p, pattern, size_t(done));
    while (done < bytes) {
        const uint64_t k = std::min(done, bytes - done);
        std::memcpy(p + done, p, size_t(k));
        done += k;
    }
}

// GL 4.6 Table 17.3: the logical operations on source and destination bits.
uint8_t logic(uint32_t op, uint8_t s, uint8_t d) {
    switch (op) {
        case 0x1500:  // GL_CLEAR
            return 0;
        case 0x1501:  // GL_AND
            return s & d;
        case 0x1502:  // GL_AND_REVERSE
            return uint8_t(s & ~d);
        case 0x1504:  // GL_AND_INVERTED
            return uint8_t(~s & d);
        case 0x1505:  // GL_NOOP
            return d;
        case 0x1506:  // GL_XOR
            return s ^ d;
        case 0x1507:  // GL_OR
            return s | d;
        case 0x1508:  // GL_NOR
            return uint8_t(~(s | d));
        case 0x1509:  // GL_EQUIV
            return uint8_t(~(s ^ d));
        case 0x150A:  // GL_INVERT
            return uint8_t(~d);
        case 0x150B:  // GL_OR_REVERSE
            return uint8_t(s | ~d);
        case 0x150C:  // GL_COPY_INVERTED
            return uint8_t(~s);
        case 0x150D:  // GL_OR_INVERTED
            return uint8_t(~s | d);
        case 0x150E:  // GL_NAND
            return uint8_t(~(s & d));
        case 0x150F:  // GL_SET
            return 0xff;
        default:  // GL_COPY
            return s;
    }
}

}  // namespace

bool Rop::write_color(int32_t x, int32_t y, const RGBA& c, uint32_t target) {
    if (target >= gcs::kMaxColorTargets || !color_[target] || (st_.color_mask & 0xf) == 0)
        return false;
    uint8_t* p = color_[target] + color_layout_[target].offset(uint32_t(x), uint32_t(y));
    const gcs::Format f = st_.target(target).format;
    // GL 4.6 §17.3.7: with GL_FRAMEBUFFER_SRGB an sRGB target blends in linear
    // and stores the result sRGB-encoded.
    const bool srgb = st_.framebuffer_srgb && f == gcs::Format::SRGBA8;
    // GL 4.6 §17.3.9: the logical operation works on the bits a fixed-point
    // target stores ("Logical operation has no effect on a floating-point
    // destination color buffer, or [an sRGB one under FRAMEBUFFER_SRGB].
    // However, if logic operation is enabled, blending is still disabled").
    // Being bitwise, it is the same on each byte of the encoded texels.
    if (st_.logic_op && !gcs::format_info(f).is_float && !srgb) {
        const uint32_t bpp = gcs::bytes_per_texel(f);
        uint8_t src[16], res[16];
        RGBA s = c;
        for (auto& ch : s) ch = std::clamp(ch, 0.0f, 1.0f);
        encode(f, s, src);
        for (uint32_t i = 0; i < bpp; ++i) res[i] = logic(st_.logic_op, src[i], p[i]);
        if (st_.color_mask != 0xf) {
            const RGBA raw = decode(f, p);
            RGBA merged = decode(f, res);
            for (size_t ch = 0; ch < 4; ++ch)
                if (!(st_.color_mask & (1u << ch))) merged[ch] = raw[ch];
            encode(f, merged, res);
        }
        std::memcpy(p, res, bpp);
        ++counters_.pixels_written;
        return true;
    }
    const bool blending = st_.blend && !st_.logic_op;
    if (f == gcs::Format::RGBA8 || f == gcs::Format::BGRA8) {
        // The common targets, as decode() and encode() convert them, with
        // no RGBA passed through memory on the way (the 16-byte reload of
        // two 8-byte halves stalled on store forwarding: half of this
        // function's time on a blended 1080p capture).
        const uint32_t r = f == gcs::Format::BGRA8 ? 2 : 0, b = 2 - r;
        const uint32_t at[4] = {r, 1, b, 3};  // each channel's byte
        float out[4] = {c[0], c[1], c[2], c[3]};
        if (blending || st_.color_mask != 0xf) {
            const float raw[4] = {unorm8(p[at[0]]), unorm8(p[at[1]]), unorm8(p[at[2]]),
                                  unorm8(p[at[3]])};
            if (blending) {
                blend(out, raw, true, out);
                ++counters_.blended;
            }
            for (size_t ch = 0; ch < 4; ++ch)
                if (!(st_.color_mask & (1u << ch))) out[ch] = raw[ch];
        }
        for (size_t ch = 0; ch < 4; ++ch) p[at[ch]] = to_unorm8(out[ch]);
        ++counters_.pixels_written;
        return true;
    }
    RGBA out = c;
    if (srgb) {
        for (size_t ch = 0; ch < 3; ++ch) out[ch] = std::clamp(out[ch], 0.0f, 1.0f);
    }
    if (blending || st_.color_mask != 0xf) {
        const RGBA raw = decode(f, p);
        RGBA dst = raw;
        if (srgb)
            for (size_t ch = 0; ch < 3; ++ch) dst[ch] = srgb_to_linear(dst[ch]);
        if (blending) {
            blend(out.data(), dst.data(), !gcs::format_info(f).is_float, out.data());
            ++counters_.blended;
        }
        if (srgb)
            for (size_t ch = 0; ch < 3; ++ch) out[ch] = linear_to_srgb(out[ch]);
        for (size_t ch = 0; ch < 4; ++ch)
            if (!(st_.color_mask & (1u << ch))) out[ch] = raw[ch];
    } else if (srgb) {
        for (size_t ch = 0; ch < 3; ++ch) out[ch] = linear_to_srgb(out[ch]);
    }
    encode(f, out, p);
    ++counters_.pixels_written;
    return true;
}

Rop::HiZ* Rop::hiz() {
    if (!depth_) return nullptr;
    auto [it, made] = hiz_.try_emplace(depth_address_);
    HiZ& h = it->second;
    if (made || h.tiles_x != (depth_layout_.width + 7) / 8 ||
        h.tiles_y != (depth_layout_.height + 7) / 8) {
        h.tiles_x = (depth_layout_.width + 7) / 8;
        h.tiles_y = (depth_layout_.height + 7) / 8;
        h.zmin.assign(size_t(h.tiles_x) * h.tiles_y, 0.0f);
        h.zmax.assign(size_t(h.tiles_x) * h.tiles_y, 1.0f);
        h.dirty.assign(size_t(h.tiles_x) * h.tiles_y, 1);
    }
    return &h;
}

namespace {

// The nearest and farthest depth of [x0, x1) x [y0, y1), read run by run
// of texels that lie one after another (read_depth's values, in its order).
template <typename Read>
void depth_range(const gcs::SurfaceLayout& l, const uint8_t* base, uint32_t x0, uint32_t y0,
                 uint32_t x1, uint32_t y1, Read read, float& lo, float& hi) {
    const uint32_t bpp = l.bpp;
    l.runs(x0, y0, x1, y1, [&](uint64_t off, uint32_t, uint32_t, uint32_t n) {
        const uint8_t* p = base + off;
        for (uint32_t i = 0; i < n; ++i, p += bpp) {
            const float d = read(p);
            lo = std::min(lo, d);
            hi = std::max(hi, d);
        }
    });
}

}  // namespace

void Rop::refresh_tile(HiZ& h, uint32_t tx, uint32_t ty) {
    // A tile's 64 texels after every depth write to it: on a 1080p capture
    // of one opaque draw a frame this was 17% of the run when each texel
    // went through read_depth's format switch and the layout's offset.
    float lo = 1.0f, hi = 0.0f;
    const uint32_t x0 = tx * 8, y0 = ty * 8;
    const uint32_t x1 = std::min(x0 + 8, depth_layout_.width);
    const uint32_t y1 = std::min(y0 + 8, depth_layout_.height);
    const gcs::Format f = st_.depth.format;
    const gcs::SurfaceLayout& l = depth_layout_;
    if (f == gcs::Format::D24S8 || f == gcs::Format::D24X8)
        depth_range(
            l, depth_, x0, y0, x1, y1, [](const uint8_t* p) { return depth24(p); }, lo, hi);
    else if (f == gcs::Format::D16)
        depth_range(
            l, depth_, x0, y0, x1, y1, [](const uint8_t* p) { return depth16(p); }, lo, hi);
    else
        depth_range(
            l, depth_, x0, y0, x1, y1, [f](const uint8_t* p) { return read_depth(f, p); }, lo, hi);
    const size_t i = size_t(ty) * h.tiles_x + tx;
    h.zmin[i] = lo;
    h.zmax[i] = hi;
    h.dirty[i] = 0;
}

bool Rop::hiz_may_pass(int32_t x, int32_t y, float zmin, float zmax) {
    // Only the depth test can reject, and only without stencil side effects.
    if (!st_.depth_test || !depth_ || (st_.stencil_test && stencil_)) return true;
    HiZ* h = cur_hiz_;
    const auto tx = uint32_t(x) / 8, ty = uint32_t(y) / 8;
    if (tx >= h->tiles_x || ty >= h->tiles_y) return true;
    ++counters_.hiz_tests;
    const size_t i = size_t(ty) * h->tiles_x + tx;
    if (h->dirty[i]) refresh_tile(*h, tx, ty);
    const gcs::Format f = st_.depth.format;
    const float qmin = quantize_depth(f, zmin), qmax = quantize_depth(f, zmax);
    bool may = true;
    switch (st_.depth_func) {
        case GL_NEVER:
            may = false;
            break;
        case GL_LESS:
            may = qmin < h->zmax[i];
            break;
        case GL_LEQUAL:
            may = qmin <= h->zmax[i];
            break;
        case GL_GREATER:
            may = qmax > h->zmin[i];
            break;
        case GL_GEQUAL:
            may = qmax >= h->zmin[i];
            break;
        case GL_EQUAL:
            may = qmin <= h->zmax[i] && qmax >= h->zmin[i];
            break;
        default:
            break;
    }
    if (!may) ++counters_.hiz_rejects;
    return may;
}

void Rop::invalidate(uint64_t address) {
    auto it = hiz_.find(address);
    if (it != hiz_.end()) std::fill(it->second.dirty.begin(), it->second.dirty.end(), 1);
}

void Rop::clear(uint32_t mask, const RGBA& color, float depth, uint32_t stencil) {
    ++counters_.clears;
    uint32_t layers = 1;
    for (uint32_t t = 0; t < gcs::kMaxColorTargets; ++t)
        if (color0_[t]) layers = std::max(layers, st_.target(t).layers);
    if (depth0_) layers = std::max(layers, st_.depth.layers);
    if (stencil0_) layers = std::max(layers, st_.stencil.layers);
    const uint32_t selected = layer_;
    for (uint32_t l = 0; l < layers; ++l) {
        select_layer(l);
        clear_layer(mask, color, depth, stencil);
    }
    select_layer(selected);
}

void Rop::clear_layer(uint32_t mask, const RGBA& color, float depth, uint32_t stencil) {
    // The sample slots to clear: the whole surface, or the scissor box's pixels' samples.
    auto region = [&](const gcs::SurfaceLayout& l, const gcs::SurfaceDesc& d, int32_t& x0,
                      int32_t& y0, int32_t& x1, int32_t& y1) {
        x0 = 0;
        y0 = 0;
        x1 = int32_t(l.width);
        y1 = int32_t(l.height);
        if (st_.scissor) {
            const auto gx = int32_t(d.grid().x), gy = int32_t(d.grid().y);
            x0 = std::max(x0, st_.sc_x * gx);
            y0 = std::max(y0, st_.sc_y * gy);
            x1 = std::min(x1, (st_.sc_x + st_.sc_w) * gx);
            y1 = std::min(y1, (st_.sc_y + st_.sc_h) * gy);
        }
        x1 = std::max(x1, x0);  // a scissor box outside the surface: nothing
        y1 = std::max(y1, y0);
    };
    int32_t x0, y0, x1, y1;
    // Every bound colour target (GL clears every draw buffer).
    for (uint32_t t = 0; t < gcs::kMaxColorTargets; ++t) {
        if ((mask & GL_COLOR_BUFFER_BIT) && color_[t] && (st_.color_mask & 0xf)) {
            const gcs::SurfaceLayout& cl = color_layout_[t];
            region(cl, st_.target(t), x0, y0, x1, y1);
            const gcs::Format f = st_.target(t).format;
            const uint32_t bpp = cl.bpp;
            uint8_t packed[16];
            RGBA cc = color;
            // The clear colour is converted too (GL 4.6 §17.4.3).
            if (st_.framebuffer_srgb && f == gcs::Format::SRGBA8)
                for (size_t ch = 0; ch < 3; ++ch)
                    cc[ch] = linear_to_srgb(std::clamp(cc[ch], 0.0f, 1.0f));
            encode(f, cc, packed);
            // One tile row of the packed colour, copied over each run.
            std::array<uint8_t, 256 * 16> row;
            for (uint32_t i = 0; i < cl.tile.w; ++i) std::memcpy(row.data() + i * bpp, packed, bpp);
            if (st_.color_mask == 0xf && covers_whole(cl, x0, y0, x1, y1)) {
                fill_repeating(color_[t], cl.size_bytes(), row.data(), size_t(cl.tile.w) * bpp);
                counters_.cleared_pixels += uint64_t(cl.width) * cl.height;
                continue;
            }
            cl.runs(uint32_t(x0), uint32_t(y0), uint32_t(x1), uint32_t(y1),
                    [&](uint64_t off, uint32_t, uint32_t, uint32_t n) {
                        uint8_t* p = color_[t] + off;
                        if (st_.color_mask == 0xf) {
                            std::memcpy(p, row.data(), size_t(n) * bpp);
                        } else {
                            for (uint32_t i = 0; i < n; ++i, p += bpp) {
                                RGBA old = decode(f, p), c = cc;
                                for (size_t ch = 0; ch < 4; ++ch)
                                    if (!(st_.color_mask & (1u << ch))) c[ch] = old[ch];
                                encode(f, c, p);
                            }
                        }
                        counters_.cleared_pixels += n;
                    });
        }
    }
    const auto wm = static_cast<uint8_t>(st_.front.write_mask);
    bool stencil_done = false;
    if ((mask & GL_DEPTH_BUFFER_BIT) && depth_ && st_.depth_write) {
        region(depth_layout_, st_.depth, x0, y0, x1, y1);
        const gcs::Format f = st_.depth.format;
        const uint32_t bpp = depth_layout_.bpp;
        // One tile row of the cleared texel, copied over each run. D24S8's
        // depth is its first three bytes and its stencil the fourth: the
        // stencil byte is kept, unless the same clear writes all of it.
        const bool packed = f == gcs::Format::D24S8;
        const bool with_stencil =
            packed && (mask & GL_STENCIL_BUFFER_BIT) && stencil_ == depth_ && wm == 0xff;
        std::array<uint8_t, 256 * 16> row{};
        for (uint32_t i = 0; i < depth_layout_.tile.w; ++i) {
            write_depth(f, depth, row.data() + i * bpp);
            if (with_stencil) write_stencil(f, uint8_t(stencil), row.data() + i * bpp);
        }
        if ((!packed || with_stencil) && covers_whole(depth_layout_, x0, y0, x1, y1))
            fill_repeating(depth_, depth_layout_.size_bytes(), row.data(),
                           size_t(depth_layout_.tile.w) * bpp);
        else
            depth_layout_.runs(uint32_t(x0), uint32_t(y0), uint32_t(x1), uint32_t(y1),
                               [&](uint64_t off, uint32_t, uint32_t, uint32_t n) {
                                   uint8_t* p = depth_ + off;
                                   if (!packed || with_stencil) {
                                       std::memcpy(p, row.data(), size_t(n) * bpp);
                                   } else {
                                       for (uint32_t i = 0; i < n; ++i, p += bpp)
                                           std::memcpy(p, row.data(), 3);
                                   }
                               });
        invalidate(depth_address_);
        stencil_done = with_stencil;
    }
    if ((mask & GL_STENCIL_BUFFER_BIT) && stencil_ && !stencil_done) {
        region(stencil_layout_, st_.stencil, x0, y0, x1, y1);
        const gcs::Format f = st_.stencil.format;
        const uint32_t bpp = stencil_layout_.bpp;
        stencil_layout_.runs(
            uint32_t(x0), uint32_t(y0), uint32_t(x1), uint32_t(y1),
            [&](uint64_t off, uint32_t, uint32_t, uint32_t n) {
                uint8_t* p = stencil_ + off;
                for (uint32_t i = 0; i < n; ++i, p += bpp)
                    write_stencil(f, uint8_t((stencil & wm) | (read_stencil(f, p) & ~wm)), p);
            });
    }
}

}  // namespace gpusim::func
