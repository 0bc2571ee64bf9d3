// Per-fragment operations against the OpenGL ES 2.0 specification's
// formulas (§4.1): the stencil test and its operations, every depth
// function, every blend factor and equation, colour masks, and clears.

#include <GLES3/gl32.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string_view>

#include "func/rop.hpp"
#include "func/surface_ops.hpp"
#include "func/texel.hpp"

using namespace gpusim;
using namespace gpusim::func;

namespace {

struct Target {
    GpuMemory mem;
    HiZStore hiz;
    Rop rop{mem, hiz};
    RopState st;
    Target(gcs::Format color = gcs::Format::RGBA8, gcs::Format depth = gcs::Format::D24S8) {
        auto surf = [&](uint64_t at, gcs::Format f) {
            gcs::SurfaceDesc s;
            s.address = GpuMemory::kBase + at;
            s.width = 16;
            s.height = 16;
            s.format = f;
            s.tile = {8, 8};
            return s;
        };
        st.color = surf(0x10000, color);
        st.depth = surf(0x20000, depth);
        st.stencil = st.depth;
        st.front = st.back = StencilFace{GL_ALWAYS, 0, 0xff, 0xff, GL_KEEP, GL_KEEP, GL_KEEP};
        rop.set_state(st);
    }
    void apply() { rop.set_state(st); }
    RGBA pixel(int x, int y) {
        return decode(st.color.format,
                      mem.at(st.color.address + st.color.layout().offset(x, y), 16));
    }
    float depth(int x, int y) {
        return read_depth(st.depth.format,
                          mem.at(st.depth.address + st.depth.layout().offset(x, y), 4));
    }
    uint8_t stencil(int x, int y) {
        return read_stencil(st.depth.format,
                            mem.at(st.depth.address + st.depth.layout().offset(x, y), 4));
    }
};

}  // namespace

TEST(Rop, EveryDepthFunction) {
    struct Case {
        uint32_t func;
        bool less, equal, greater;
    };
    const Case cases[] = {{GL_NEVER, 0, 0, 0},  {GL_LESS, 1, 0, 0},    {GL_EQUAL, 0, 1, 0},
                          {GL_LEQUAL, 1, 1, 0}, {GL_GREATER, 0, 0, 1}, {GL_NOTEQUAL, 1, 0, 1},
                          {GL_GEQUAL, 0, 1, 1}, {GL_ALWAYS, 1, 1, 1}};
    for (const Case& c : cases) {
        Target t;
        t.rop.clear(GL_DEPTH_BUFFER_BIT, {}, 0.5f, 0);
        t.st.depth_test = true;
        t.st.depth_func = c.func;
        t.st.depth_write = false;
        t.apply();
        EXPECT_EQ(t.rop.depth_stencil(1, 1, 0.25f, true), c.less) << c.func;
        EXPECT_EQ(t.rop.depth_stencil(1, 1, 0.5f, true), c.equal) << c.func;
        EXPECT_EQ(t.rop.depth_stencil(1, 1, 0.75f, true), c.greater) << c.func;
    }
}

TEST(Rop, DepthWritesAtTheBufferPrecision) {
    Target t;
    t.rop.clear(GL_DEPTH_BUFFER_BIT, {}, 1.0f, 0);
    t.st.depth_test = true;
    t.st.depth_func = GL_LESS;
    t.apply();
    EXPECT_TRUE(t.rop.depth_stencil(2, 3, 0.3f, true));
    EXPECT_FLOAT_EQ(t.depth(2, 3), std::round(0.3f * 16777215.0f) / 16777215.0f);
    // A value that quantizes to the stored one is not less than it.
    EXPECT_FALSE(t.rop.depth_stencil(2, 3, 0.3f + 1e-9f, true));
    t.st.depth_write = false;
    t.apply();
    EXPECT_TRUE(t.rop.depth_stencil(2, 3, 0.1f, true));
    EXPECT_FLOAT_EQ(t.depth(2, 3), std::round(0.3f * 16777215.0f) / 16777215.0f);
}

TEST(Rop, StencilTestAndOperations) {
    // (ref & mask) func (stencil & mask); sfail / dpfail / dppass operations,
    // written through the write mask.
    Target t;
    t.rop.clear(GL_STENCIL_BUFFER_BIT | GL_DEPTH_BUFFER_BIT, {}, 0.5f, 5);
    t.st.stencil_test = true;
    t.st.depth_test = true;
    t.st.depth_func = GL_LESS;
    t.st.depth_write = false;
    t.st.front = {GL_EQUAL, 5, 0xff, 0xff, GL_ZERO, GL_INCR, GL_REPLACE};
    t.st.back = {GL_NOTEQUAL, 5, 0xff, 0x0f, GL_INVERT, GL_DECR, GL_KEEP};
    t.apply();
    EXPECT_TRUE(t.rop.depth_stencil(0, 0, 0.2f, true));  // passes both: REPLACE with 5
    EXPECT_EQ(t.stencil(0, 0), 5);
    EXPECT_FALSE(t.rop.depth_stencil(1, 0, 0.9f, true));  // depth fails: INCR
    EXPECT_EQ(t.stencil(1, 0), 6);
    EXPECT_FALSE(t.rop.depth_stencil(2, 0, 0.2f,
                                     false));  // back face: 5 != 5 fails: INVERT through mask 0x0f
    EXPECT_EQ(t.stencil(2, 0), (5 & 0xf0) | (~5 & 0x0f));
    t.st.front = {GL_ALWAYS, 0, 0xff, 0xff, GL_KEEP, GL_KEEP, GL_DECR};
    t.apply();
    for (int k = 0; k < 7; ++k) t.rop.depth_stencil(3, 0, 0.2f, true);
    EXPECT_EQ(t.stencil(3, 0), 0);  // DECR clamps at 0
    t.st.front.zpass = GL_DECR_WRAP;
    t.apply();
    t.rop.depth_stencil(3, 0, 0.2f, true);
    EXPECT_EQ(t.stencil(3, 0), 255);  // DECR_WRAP wraps
    t.st.front.zpass = GL_INCR_WRAP;
    t.apply();
    t.rop.depth_stencil(3, 0, 0.2f, true);
    EXPECT_EQ(t.stencil(3, 0), 0);
}

namespace {

// GL ES 3.2 Table 15.2: every blend factor, and factor `fac`'s value for
// channel c given the source, destination and constant colours.
const uint32_t kBlendFactors[] = {GL_ZERO,
                                  GL_ONE,
                                  GL_SRC_COLOR,
                                  GL_ONE_MINUS_SRC_COLOR,
                                  GL_DST_COLOR,
                                  GL_ONE_MINUS_DST_COLOR,
                                  GL_SRC_ALPHA,
                                  GL_ONE_MINUS_SRC_ALPHA,
                                  GL_DST_ALPHA,
                                  GL_ONE_MINUS_DST_ALPHA,
                                  GL_CONSTANT_COLOR,
                                  GL_ONE_MINUS_CONSTANT_COLOR,
                                  GL_CONSTANT_ALPHA,
                                  GL_ONE_MINUS_CONSTANT_ALPHA,
                                  GL_SRC_ALPHA_SATURATE};
const uint32_t kBlendEquations[] = {GL_FUNC_ADD, GL_FUNC_SUBTRACT, GL_FUNC_REVERSE_SUBTRACT, GL_MIN,
                                    GL_MAX};

float blend_factor(uint32_t fac, int c, const RGBA& src, const RGBA& dst, const RGBA& k) {
    switch (fac) {
        case GL_ZERO:
            return 0;
        case GL_ONE:
            return 1;
        case GL_SRC_COLOR:
            return src[size_t(c)];
        case GL_ONE_MINUS_SRC_COLOR:
            return 1 - src[size_t(c)];
        case GL_DST_COLOR:
            return dst[size_t(c)];
        case GL_ONE_MINUS_DST_COLOR:
            return 1 - dst[size_t(c)];
        case GL_SRC_ALPHA:
            return src[3];
        case GL_ONE_MINUS_SRC_ALPHA:
            return 1 - src[3];
        case GL_DST_ALPHA:
            return dst[3];
        case GL_ONE_MINUS_DST_ALPHA:
            return 1 - dst[3];
        case GL_CONSTANT_COLOR:
            return k[size_t(c)];
        case GL_ONE_MINUS_CONSTANT_COLOR:
            return 1 - k[size_t(c)];
        case GL_CONSTANT_ALPHA:
            return k[3];
        case GL_ONE_MINUS_CONSTANT_ALPHA:
            return 1 - k[3];
        case GL_SRC_ALPHA_SATURATE:
            return c == 3 ? 1 : std::min(src[3], 1 - dst[3]);
    }
    return -1;
}

// The equation's value for channel c (the factors apply to the add and
// subtract equations only).
float blend_equation(uint32_t eq, float s, float fs, float d, float fd) {
    switch (eq) {
        case GL_FUNC_SUBTRACT:
            return s * fs - d * fd;
        case GL_FUNC_REVERSE_SUBTRACT:
            return d * fd - s * fs;
        case GL_MIN:
            return std::min(s, d);
        case GL_MAX:
            return std::max(s, d);
    }
    return s * fs + d * fd;
}

}  // namespace

TEST(Rop, EveryBlendFactorAndEquation) {
    const RGBA src{0.8f, 0.4f, 0.2f, 0.6f}, dst{0.1f, 0.5f, 0.9f, 0.3f},
        k{0.25f, 0.5f, 0.75f, 0.2f};
    for (uint32_t sf : kBlendFactors)
        for (uint32_t eq : kBlendEquations) {
            const uint32_t df = kBlendFactors[(sf * 7 + eq) % 15];
            Target t(gcs::Format::RGBA32F);  // a float target: no quantization, no clamping of the
                                             // result
            t.rop.clear(GL_COLOR_BUFFER_BIT, dst, 1, 0);
            t.st.blend = true;
            t.st.src_rgb = t.st.src_a = sf;
            t.st.dst_rgb = t.st.dst_a = df;
            t.st.eq_rgb = t.st.eq_a = eq;
            t.st.blend_color = k;
            t.apply();
            t.rop.write_color(4, 4, src);
            const RGBA got = t.pixel(4, 4);
            for (int c = 0; c < 4; ++c) {
                const float want =
                    blend_equation(eq, src[size_t(c)], blend_factor(sf, c, src, dst, k),
                                   dst[size_t(c)], blend_factor(df, c, src, dst, k));
                EXPECT_NEAR(got[size_t(c)], want, 1e-6)
                    << "sfactor 0x" << std::hex << sf << " dfactor 0x" << df << " eq 0x" << eq
                    << std::dec << " channel " << c;
            }
        }
}

TEST(Rop, FixedPointTargetsClampAndRound) {
    Target t;
    t.rop.clear(GL_COLOR_BUFFER_BIT, {0.5f, 0.5f, 0.5f, 0.5f}, 1, 0);
    t.st.blend = true;
    t.st.src_rgb = t.st.src_a = GL_ONE;
    t.st.dst_rgb = t.st.dst_a = GL_ONE;
    t.apply();
    t.rop.write_color(0, 0, {2.0f, -1.0f, 0.25f, 0.0f});  // source clamped to [0, 1] first
    const RGBA got = t.pixel(0, 0);
    EXPECT_FLOAT_EQ(got[0], 1.0f);
    EXPECT_FLOAT_EQ(got[1], 128.0f / 255.0f);  // clear 0.5 stored as 128
    EXPECT_FLOAT_EQ(got[2], std::round((128.0f / 255.0f + 0.25f) * 255.0f) / 255.0f);
}

TEST(Rop, ColorMaskAndScissoredClear) {
    Target t;
    t.rop.clear(GL_COLOR_BUFFER_BIT, {0.2f, 0.4f, 0.6f, 0.8f}, 1, 0);
    t.st.color_mask = 0x5;  // red and blue only
    t.apply();
    t.rop.write_color(1, 1, {1, 1, 1, 1});
    RGBA p = t.pixel(1, 1);
    EXPECT_FLOAT_EQ(p[0], 1.0f);
    EXPECT_NEAR(p[1], 0.4f, 0.003);
    EXPECT_FLOAT_EQ(p[2], 1.0f);
    EXPECT_NEAR(p[3], 0.8f, 0.003);
    t.st.color_mask = 0xf;
    t.st.scissor = true;
    t.st.sc_x = 4;
    t.st.sc_y = 5;
    t.st.sc_w = 3;
    t.st.sc_h = 2;
    t.apply();
    t.rop.clear(GL_COLOR_BUFFER_BIT, {0, 0, 0, 0}, 1, 0);
    for (int y = 0; y < 16; ++y)
        for (int x = 0; x < 16; ++x) {
            const bool in = x >= 4 && x < 7 && y >= 5 && y < 7;
            EXPECT_EQ(t.pixel(x, y)[3] == 0.0f, in) << x << "," << y;
        }
    EXPECT_EQ(t.rop.counters().cleared_pixels, 16u * 16 + 6);
}

// GL 4.6 §17.3.9, Table 17.3: with a logical operation the stored bits
// become op(s, d) of the fragment's colour (in the target's format) and the
// stored value, in place of blending; a floating-point target takes the
// colour unblended ("Logical operation has no effect on a floating-point
// destination color buffer ... However, if logic operation is enabled,
// blending is still disabled").
TEST(Rop, LogicalOperationsCombineTheStoredBits) {
    const uint8_t s = 0b1100'1010, d = 0b1010'0110;
    const std::pair<uint32_t, uint8_t> ops[] = {{0x1500, 0},
                                                {0x1501, s & d},
                                                {0x1502, uint8_t(s & ~d)},
                                                {0x1503, s},
                                                {0x1504, uint8_t(~s & d)},
                                                {0x1505, d},
                                                {0x1506, s ^ d},
                                                {0x1507, s | d},
                                                {0x1508, uint8_t(~(s | d))},
                                                {0x1509, uint8_t(~(s ^ d))},
                                                {0x150A, uint8_t(~d)},
                                                {0x150B, uint8_t(s | ~d)},
                                                {0x150C, uint8_t(~s)},
                                                {0x150D, uint8_t(~s | d)},
                                                {0x150E, uint8_t(~(s & d))},
                                                {0x150F, 0xff}};
    for (const auto& [op, want] : ops) {
        Target t;
        t.rop.clear(GL_COLOR_BUFFER_BIT, {d / 255.0f, 0, 1, 1}, 1, 0);
        t.st.logic_op = op;
        t.st.blend = true;  // replaced by the logical operation
        t.st.src_rgb = t.st.dst_rgb = GL_ONE;
        t.st.color_mask = 0xd;  // green kept
        t.apply();
        t.rop.write_color(2, 3, {s / 255.0f, 1, 0, 1});
        const RGBA p = t.pixel(2, 3);
        EXPECT_EQ(std::lround(p[0] * 255), want) << std::hex << op;
        EXPECT_EQ(p[1], 0.0f) << "masked";
    }
    Target f(gcs::Format::RGBA32F);
    f.rop.clear(GL_COLOR_BUFFER_BIT, {0.5f, 0.5f, 0.5f, 0.5f}, 1, 0);
    f.st.logic_op = 0x1506;
    f.st.blend = true;
    f.st.src_rgb = f.st.dst_rgb = f.st.src_a = f.st.dst_a = GL_ONE;
    f.apply();
    f.rop.write_color(0, 0, {0.25f, 0.25f, 0.25f, 0.25f});
    EXPECT_EQ(f.pixel(0, 0)[0], 0.25f);
}

TEST(Rop, HierarchicalZRejectsOnlyQuadsThatWouldFail) {
    Target t;
    t.rop.clear(GL_DEPTH_BUFFER_BIT, {}, 0.5f, 0);
    t.st.depth_test = true;
    t.st.depth_func = GL_LESS;
    t.apply();
    EXPECT_FALSE(t.rop.hiz_may_pass(0, 0, 0.6f, 0.7f));
    EXPECT_TRUE(t.rop.hiz_may_pass(0, 0, 0.4f, 0.7f));
    // After a nearer depth is written the tile's farthest value is still 0.5.
    EXPECT_TRUE(t.rop.depth_stencil(0, 0, 0.1f, true));
    EXPECT_FALSE(t.rop.hiz_may_pass(2, 2, 0.55f, 0.6f));
    EXPECT_TRUE(t.rop.hiz_may_pass(2, 2, 0.45f, 0.6f));
    EXPECT_EQ(t.rop.counters().hiz_rejects, 2u);
}

// GL 4.6 §17.3.7: with GL_FRAMEBUFFER_SRGB an sRGB colour target stores
// c_s = 12.92 c_l (c_l < 0.0031308) or 1.055 c_l^(1/2.4) - 0.055, and blends
// with the destination converted to linear by §8.24's inverse; without it the
// bytes are written as they are. Alpha is never converted.
TEST(Rop, SrgbTargetsEncodeOnWriteAndBlendInLinear) {
    EXPECT_NEAR(linear_to_srgb(0.5f), 0.735357f, 1e-5f);
    EXPECT_NEAR(linear_to_srgb(0.002f), 0.02584f, 1e-5f);
    EXPECT_NEAR(srgb_to_linear(0.5f), 0.214041f, 1e-5f);
    EXPECT_NEAR(srgb_to_linear(linear_to_srgb(0.3f)), 0.3f, 1e-5f);
    Target t(gcs::Format::SRGBA8);
    t.st.framebuffer_srgb = true;
    t.apply();
    t.rop.write_color(2, 3, {0.5f, 0.0f, 1.0f, 0.5f});
    RGBA p = t.pixel(2, 3);
    EXPECT_NEAR(p[0], std::round(0.735357f * 255) / 255, 1e-6f);
    EXPECT_EQ(p[1], 0.0f);
    EXPECT_EQ(p[2], 1.0f);
    EXPECT_NEAR(p[3], std::round(0.5f * 255) / 255, 1e-6f) << "alpha is linear";
    // Additive blending of two linear halves makes linear 1.0 (the bytes
    // hold sRGB 0.735 + 0.735 would be 1.47 without the conversion, clamped).
    t.st.blend = true;
    t.st.src_rgb = t.st.dst_rgb = t.st.src_a = t.st.dst_a = GL_ONE;
    t.apply();
    t.rop.write_color(5, 5, {0.25f, 0.25f, 0.25f, 1.0f});
    t.rop.write_color(5, 5, {0.25f, 0.25f, 0.25f, 1.0f});
    p = t.pixel(5, 5);
    EXPECT_NEAR(p[0], std::round(0.735357f * 255) / 255, 1.5f / 255)
        << "0.25 + 0.25 in linear, stored as sRGB 0.735";
    // With GL_FRAMEBUFFER_SRGB off the target is plain UNORM.
    Target u(gcs::Format::SRGBA8);
    u.rop.write_color(1, 1, {0.5f, 0.5f, 0.5f, 1.0f});
    EXPECT_NEAR(u.pixel(1, 1)[0], 128.0f / 255, 1e-6f);
}

// GL 4.6 §17.4.3: "When Clear is called, the only per-fragment operations
// that are applied (if enabled) are the pixel ownership test, the scissor
// test, sRGB conversion, and dithering. The masking operations described in
// section 17.4.2 are also applied." A scissor box across tile boundaries
// clears exactly its pixels in every buffer; the colour mask keeps the
// masked channels, the stencil write mask the masked bits, and a depth clear
// of a D24S8 buffer keeps each texel's stencil (and a depth and stencil clear
// writes both). A box wholly outside clears nothing.
namespace {
// A depth as the format stores it and reads it back.
float stored_depth(gcs::Format f, float z) {
    uint8_t b[4] = {};
    write_depth(f, z, b);
    return read_depth(f, b);
}
}  // namespace

TEST(Rop, AScissoredClearAcrossTilesClearsExactlyItsBox) {
    for (const gcs::Format depth_format :
         {gcs::Format::D24S8, gcs::Format::D16, gcs::Format::D32F}) {
        Target t(gcs::Format::RGBA8, depth_format);
        const bool stencil = depth_format == gcs::Format::D24S8;
        t.rop.clear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT | GL_STENCIL_BUFFER_BIT,
                    {0.2f, 0.4f, 0.6f, 0.8f}, 0.25f, 0x5a);
        t.st.scissor = true;
        t.st.sc_x = 3;  // 3..12 x 6..9: four tiles of 8x8
        t.st.sc_y = 6;
        t.st.sc_w = 10;
        t.st.sc_h = 4;
        t.st.color_mask = 0xd;  // red, blue and alpha: green left alone
        t.st.front.write_mask = t.st.back.write_mask = 0x0f;
        t.apply();
        t.rop.clear(GL_COLOR_BUFFER_BIT | GL_STENCIL_BUFFER_BIT, {1, 1, 1, 1}, 0, 0xff);
        t.rop.clear(GL_DEPTH_BUFFER_BIT, {}, 0.75f, 0);
        for (int y = 0; y < 16; ++y)
            for (int x = 0; x < 16; ++x) {
                const bool in = x >= 3 && x < 13 && y >= 6 && y < 10;
                const RGBA p = t.pixel(x, y);
                EXPECT_EQ(p[0], in ? 1.0f : 51.0f / 255.0f) << x << "," << y;
                EXPECT_EQ(p[1], 102.0f / 255.0f) << x << "," << y;
                EXPECT_EQ(p[2], in ? 1.0f : 153.0f / 255.0f) << x << "," << y;
                EXPECT_EQ(t.depth(x, y), stored_depth(depth_format, in ? 0.75f : 0.25f))
                    << x << "," << y;
                if (stencil) {
                    EXPECT_EQ(t.stencil(x, y), in ? 0x5f : 0x5a) << x << "," << y;
                }
            }
        // Depth and stencil together, the whole stencil written: both bytes.
        t.st.front.write_mask = t.st.back.write_mask = 0xff;
        t.apply();
        t.rop.clear(GL_DEPTH_BUFFER_BIT | GL_STENCIL_BUFFER_BIT, {}, 1.0f, 0x33);
        EXPECT_EQ(t.depth(3, 6), 1.0f);
        EXPECT_EQ(t.depth(2, 6), t.depth(0, 0));
        if (stencil) {
            EXPECT_EQ(t.stencil(12, 9), 0x33);
            EXPECT_EQ(t.stencil(13, 9), 0x5a);
        }
        // A box outside the surface.
        t.st.sc_x = -20;
        t.st.sc_w = 5;
        t.apply();
        const uint64_t before = t.rop.counters().cleared_pixels;
        t.rop.clear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT, {0, 0, 0, 0}, 0.5f, 0);
        EXPECT_EQ(t.rop.counters().cleared_pixels, before);
        EXPECT_EQ(t.depth(3, 6), 1.0f);
        EXPECT_EQ(t.rop.counters().cleared_pixels, 16u * 16 + 40);
    }
}

// A clear of a whole surface whose tiles hold no texel outside it fills the
// surface's bytes as one block; any other shape goes tile row by tile row.
// Either way every texel has the cleared value (GL 4.6 §17.4.3), D24S8's
// stencil byte is kept when only depth is cleared, and no byte past the
// surface is touched.
TEST(Rop, AWholeSurfaceClearWritesEveryTexelAndNothingPastIt) {
    struct Shape {
        uint32_t w, h;
        gcs::TileShape tile;
    };
    for (const Shape sh : {Shape{16, 16, {8, 8}}, Shape{32, 8, {4, 2}}, Shape{20, 12, {8, 8}},
                           Shape{16, 12, {16, 4}}}) {
        SCOPED_TRACE(std::to_string(sh.w) + "x" + std::to_string(sh.h));
        Target t(gcs::Format::RGBA8, gcs::Format::D24S8);
        for (gcs::SurfaceDesc* d : {&t.st.color, &t.st.depth}) {
            d->width = sh.w;
            d->height = sh.h;
            d->tile = sh.tile;
        }
        t.st.stencil = t.st.depth;
        // A byte just past each surface, which no clear may write.
        const uint64_t color_end = t.st.color.address + t.st.color.layout().size_bytes();
        const uint64_t depth_end = t.st.depth.address + t.st.depth.layout().size_bytes();
        *t.mem.at(color_end, 1) = 0xa5;
        *t.mem.at(depth_end, 1) = 0xa5;
        t.apply();
        t.rop.clear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT | GL_STENCIL_BUFFER_BIT,
                    {0.2f, 0.4f, 0.6f, 0.8f}, 0.25f, 0x5a);
        // Depth alone: D24S8's stencil stays.
        t.rop.clear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT, {1, 0, 1, 0}, 0.75f, 0);
        for (uint32_t y = 0; y < sh.h; ++y)
            for (uint32_t x = 0; x < sh.w; ++x) {
                const RGBA p = t.pixel(int(x), int(y));
                EXPECT_EQ(p[0], 1.0f) << x << "," << y;
                EXPECT_EQ(p[1], 0.0f) << x << "," << y;
                EXPECT_EQ(p[3], 0.0f) << x << "," << y;
                EXPECT_EQ(t.depth(int(x), int(y)), stored_depth(gcs::Format::D24S8, 0.75f))
                    << x << "," << y;
                EXPECT_EQ(t.stencil(int(x), int(y)), 0x5a) << x << "," << y;
            }
        EXPECT_EQ(*t.mem.at(color_end, 1), 0xa5);
        EXPECT_EQ(*t.mem.at(depth_end, 1), 0xa5);
        EXPECT_EQ(t.rop.counters().cleared_pixels, 2u * sh.w * sh.h);
    }
}

// A frame read back (the PNGs, the snapshots): each pixel's colour clamped
// and rounded to 8 bits, the rows bottom to top in GL (row 0 is the bottom
// of the display). For the formats of a byte per channel the stored bytes
// are copied; this holds them to the conversion, for every byte value, in
// every channel and at every position in a tile.
TEST(Rop, AFrameReadBackIsEachPixelsColourInBytes) {
    for (const gcs::Format f : {gcs::Format::RGBA8, gcs::Format::SRGBA8, gcs::Format::RGBX8,
                                gcs::Format::BGRA8, gcs::Format::RGB565, gcs::Format::RGBA16F}) {
        GpuMemory mem;
        gcs::SurfaceDesc s;
        s.address = GpuMemory::kBase + 0x10000;
        s.width = 32;
        s.height = 24;
        s.format = f;
        s.tile = {8, 4};
        const gcs::SurfaceLayout l = s.layout();
        uint8_t* base = mem.at(s.address, l.size_bytes());
        for (uint32_t y = 0; y < s.height; ++y)
            for (uint32_t x = 0; x < s.width; ++x) {
                const uint32_t i = y * s.width + x;  // 768 texels: every byte in each channel
                const RGBA c{float(i % 256) / 255.0f, float((i * 7 + 3) % 256) / 255.0f,
                             float((i * 13 + 5) % 256) / 255.0f, 1.0f};
                encode(f, c, base + l.offset(x, y));
            }
        const Image img = read_frame(mem, s);
        ASSERT_EQ(img.width, s.width);
        ASSERT_EQ(img.height, s.height);
        for (uint32_t y = 0; y < s.height; ++y)
            for (uint32_t x = 0; x < s.width; ++x) {
                const RGBA c = decode(f, base + l.offset(x, y));
                for (size_t k = 0; k < 3; ++k) {
                    const auto want = uint8_t(std::lrint(std::clamp(c[k], 0.0f, 1.0f) * 255.0f));
                    ASSERT_EQ(img.rgb[((s.height - 1 - y) * s.width + x) * 3 + k], want)
                        << gcs::format_info(f).name << " " << x << "," << y << " channel " << k;
                }
            }
    }
}

// The 8-bit targets (RGBA8, BGRA8) blend on their own path: GL ES 3.2
// §15.1.5's equations on the source clamped to [0, 1] and the destination
// read as c / 255 (§2.3.5.1), stored as round(clamp(c, 0, 1) * 255)
// (§2.3.5.2), in each format's byte order, through the colour mask.
TEST(Rop, EightBitTargetsBlendEveryFactorInTheirByteOrder) {
    const RGBA src{0.8f, 1.5f, 0.2f, 0.6f}, dst{0.1f, 0.5f, 0.9f, 0.3f},
        k{0.25f, 0.5f, 0.75f, 0.2f};
    auto byte = [](float c) { return int(std::lrint(std::clamp(c, 0.0f, 1.0f) * 255.0f)); };
    for (const gcs::Format f : {gcs::Format::RGBA8, gcs::Format::BGRA8}) {
        // Byte i of a texel holds channel order[i].
        const int order[4] = {f == gcs::Format::BGRA8 ? 2 : 0, 1, f == gcs::Format::BGRA8 ? 0 : 2,
                              3};
        for (uint32_t sf : kBlendFactors)
            for (uint32_t eq : kBlendEquations) {
                const uint32_t df = kBlendFactors[(sf * 7 + eq) % 15];
                for (const uint32_t mask : {0xfu, 0x5u}) {
                    Target t(f);
                    t.rop.clear(GL_COLOR_BUFFER_BIT, dst, 1, 0);
                    RGBA d;  // what the target holds
                    const uint8_t* p =
                        t.mem.at(t.st.color.address + t.st.color.layout().offset(4, 4), 4);
                    for (int i = 0; i < 4; ++i) d[size_t(order[i])] = float(p[i]) / 255.0f;
                    t.st.blend = true;
                    t.st.src_rgb = t.st.src_a = sf;
                    t.st.dst_rgb = t.st.dst_a = df;
                    t.st.eq_rgb = t.st.eq_a = eq;
                    t.st.blend_color = k;
                    t.st.color_mask = mask;
                    t.apply();
                    ASSERT_TRUE(t.rop.write_color(4, 4, src));
                    RGBA s = src;
                    for (auto& c : s) c = std::clamp(c, 0.0f, 1.0f);
                    for (int i = 0; i < 4; ++i) {
                        const int c = order[i];
                        const float want =
                            mask >> c & 1
                                ? blend_equation(eq, s[size_t(c)], blend_factor(sf, c, s, d, k),
                                                 d[size_t(c)], blend_factor(df, c, s, d, k))
                                : d[size_t(c)];
                        EXPECT_NEAR(int(p[i]), byte(want), 1)
                            << gcs::format_info(f).name << " sfactor 0x" << std::hex << sf
                            << " dfactor 0x" << df << " eq 0x" << eq << std::dec << " mask " << mask
                            << " byte " << i;
                    }
                }
            }
    }
}

// Hierarchical Z's tile range (the nearest and farthest depth of each 8x8
// tile, refreshed after depth writes) for each depth format, on a surface
// whose 4x2 tiles split a HiZ tile into runs of 4 texels and whose right
// and bottom HiZ tiles are partial.
TEST(Rop, HierarchicalZTakesEachTilesDepthRangeInEveryFormat) {
    for (const gcs::Format df : {gcs::Format::D24S8, gcs::Format::D16, gcs::Format::D32F}) {
        GpuMemory mem;
        HiZStore hiz;
        Rop rop{mem, hiz};
        RopState st;
        st.depth.address = GpuMemory::kBase + 0x20000;
        st.depth.width = 12;
        st.depth.height = 10;
        st.depth.format = df;
        st.depth.tile = {4, 2};
        st.stencil = st.depth;
        st.front = st.back = StencilFace{GL_ALWAYS, 0, 0xff, 0xff, GL_KEEP, GL_KEEP, GL_KEEP};
        st.depth_test = true;
        st.depth_write = true;
        st.depth_func = GL_ALWAYS;
        rop.set_state(st);
        rop.clear(GL_DEPTH_BUFFER_BIT, {}, 0.5f, 0);
        // Tile (1, 1) is 4 x 2 texels (x 8..11, y 8..9); tile (0, 0) whole.
        const struct {
            int x, y;
            float z;
        } writes[] = {
            {0, 0, 0.25f}, {7, 7, 0.75f}, {3, 5, 0.125f}, {11, 9, 0.875f}, {8, 8, 0.0625f}};
        for (const auto& w : writes) ASSERT_TRUE(rop.depth_stencil(w.x, w.y, w.z, true));
        const float lo0 = stored_depth(df, 0.125f), hi0 = stored_depth(df, 0.75f);
        const float lo1 = stored_depth(df, 0.0625f), hi1 = stored_depth(df, 0.875f);
        auto may = [&](uint32_t func, int x, int y, float zmin, float zmax) {
            st.depth_func = func;
            rop.set_state(st);
            return rop.hiz_may_pass(x, y, zmin, zmax);
        };
        const std::string_view name = gcs::format_info(df).name;
        // LESS passes only quads nearer than the farthest stored depth,
        // GREATER only those farther than the nearest.
        EXPECT_FALSE(may(GL_LESS, 2, 2, hi0, 1.0f)) << name;
        EXPECT_TRUE(may(GL_LESS, 2, 2, stored_depth(df, 0.7f), 1.0f)) << name;
        EXPECT_FALSE(may(GL_GREATER, 2, 2, 0.0f, lo0)) << name;
        EXPECT_TRUE(may(GL_GREATER, 2, 2, 0.0f, stored_depth(df, 0.2f))) << name;
        EXPECT_FALSE(may(GL_LESS, 10, 8, hi1, 1.0f)) << name;
        EXPECT_TRUE(may(GL_LESS, 10, 8, stored_depth(df, 0.8f), 1.0f)) << name;
        EXPECT_FALSE(may(GL_GREATER, 10, 8, 0.0f, lo1)) << name;
        EXPECT_TRUE(may(GL_GREATER, 10, 8, 0.0f, stored_depth(df, 0.1f))) << name;
        // Tile (1, 0) was only cleared: 0.5 both ways.
        EXPECT_FALSE(may(GL_LESS, 9, 1, stored_depth(df, 0.5f), 1.0f)) << name;
        EXPECT_TRUE(may(GL_LESS, 9, 1, stored_depth(df, 0.45f), 1.0f)) << name;
    }
}
