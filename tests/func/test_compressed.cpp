// The block-compressed formats' decoders against blocks made by hand from
// the formats' specifications: EXT_texture_compression_s3tc,
// ARB_texture_compression_rgtc, ARB_texture_compression_bptc (the Khronos
// Data Format Specification's BPTC chapter) and OpenGL ES 3.2 Appendix C
// (ETC2 / EAC). Each case builds a block field by field and checks the
// texels the specification's formulas give. The end-to-end check, random
// blocks of every format against llvmpipe bit for bit, is
// Compressed.EveryFormatDecodesAsLlvmpipeBitForBit.

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <filesystem>

#include "app/frames.hpp"
#include "app/simulation.hpp"
#include "common/half.hpp"
#include "func/compressed.hpp"
#include "func/png.hpp"
#include "support/paths.hpp"

using namespace gpusim;
using func::RGBA;
using gcs::Format;

namespace {

using Block = std::array<uint8_t, 16>;

std::array<RGBA, 16> decode(Format f, const Block& b) {
    std::array<RGBA, 16> out{};
    func::decode_block(f, b.data(), out.data());
    return out;
}

// An 8-bit channel value as the decoder returns it.
float u8(int v) {
    return float(v) / 255.0f;
}

void expect_texel(const RGBA& got, std::array<float, 4> want, const char* what) {
    for (size_t c = 0; c < 4; ++c) EXPECT_FLOAT_EQ(got[c], want[c]) << what << " channel " << c;
}

// Little-endian bit fields (S3TC, RGTC, BPTC) from bit 0 up.
struct LeBits {
    Block b{};
    uint32_t pos = 0;
    void put(uint64_t v, uint32_t n) {
        for (uint32_t k = 0; k < n; ++k, ++pos)
            if ((v >> k) & 1) b[pos / 8] |= uint8_t(1u << (pos % 8));
    }
};

// ETC2 / EAC: a big-endian 64-bit word at `off`, field [hi:lo].
void be_put(Block& b, size_t off, int hi, int lo, uint64_t v) {
    uint64_t w = 0;
    for (size_t i = 0; i < 8; ++i) w = (w << 8) | b[off + i];
    const uint64_t mask = ((uint64_t(1) << (hi - lo + 1)) - 1) << lo;
    w = (w & ~mask) | ((v << lo) & mask);
    for (size_t i = 0; i < 8; ++i) b[off + i] = uint8_t(w >> (56 - 8 * i));
}
// ETC2 pixel index (msb, lsb) of texel (x, y): pixel p = 4 x + y, its
// MSB at bit 16 + p and LSB at bit p of the colour word.
void etc_index(Block& b, size_t off, int x, int y, int index) {
    const int p = 4 * x + y;
    be_put(b, off, 16 + p, 16 + p, uint64_t(index >> 1));
    be_put(b, off, p, p, uint64_t(index & 1));
}

}  // namespace

// ---------------------------------------------------------------- S3TC --

TEST(S3tc, FourColourBlockInterpolatesThirds) {
    // "If color0 > color1 ... RGB2 = (2*RGB0 + RGB1)/3, RGB3 = (RGB0 +
    // 2*RGB1)/3" (EXT_texture_compression_s3tc). Red 0xF800 and blue 0x001F
    // expand to 255 and 0; the thirds are rounded as llvmpipe rounds them,
    // c0 + floor(85 (c1 - c0) / 256) and c0 + floor(170 (c1 - c0) / 256):
    // within one step of the exact 170 / 85.
    LeBits w;
    w.put(0xF800, 16);
    w.put(0x001F, 16);
    w.put(0b11100100, 8);  // texels 0..3: codes 0, 1, 2, 3
    const auto t = decode(Format::BC1, w.b);
    expect_texel(t[0], {1, 0, 0, 1}, "code 0");
    expect_texel(t[1], {0, 0, 1, 1}, "code 1");
    expect_texel(t[2], {u8(170), 0, u8(84), 1}, "code 2");
    expect_texel(t[3], {u8(85), 0, u8(169), 1}, "code 3");
    expect_texel(t[4], {1, 0, 0, 1}, "texel 4, code 0");
}

TEST(S3tc, ThreeColourBlockHasTransparentBlackOnlyInRgbaDxt1) {
    // "If color0 <= color1 ... RGB2 = (RGB0+RGB1)/2, RGB3 = black"; with
    // COMPRESSED_RGBA_S3TC_DXT1 code 3 is "transparent black" (alpha 0),
    // with COMPRESSED_RGB_S3TC_DXT1 it is opaque black. DXT3 and DXT5 always
    // decode four colours.
    LeBits w;
    w.put(0x001F, 16);
    w.put(0xF800, 16);
    w.put(0b11100100, 8);
    const auto rgb = decode(Format::BC1, w.b), rgba = decode(Format::BC1A, w.b);
    expect_texel(rgb[2], {u8(128), 0, u8(128), 1}, "average, rounded up");
    expect_texel(rgb[3], {0, 0, 0, 1}, "RGB: opaque black");
    expect_texel(rgba[3], {0, 0, 0, 0}, "RGBA: transparent black");
    expect_texel(rgba[0], {0, 0, 1, 1}, "RGBA: endpoints opaque");
    Block dxt5{};
    std::copy(w.b.begin(), w.b.begin() + 8, dxt5.begin() + 8);
    dxt5[0] = 255;  // alpha 255
    const auto t5 = decode(Format::BC3, dxt5);
    EXPECT_FLOAT_EQ(t5[3][2], u8(85)) << "DXT5 colours are always four: code 3 is a third";
}

TEST(S3tc, Dxt3AlphaIsExplicitFourBits) {
    // "alpha ... 4 bits per texel ... alpha = a / 15" (a 4-bit value, texel i
    // at bits 4i of the first 64 bits).
    LeBits w;
    for (uint32_t i = 0; i < 16; ++i) w.put(i, 4);
    const auto t = decode(Format::BC2, w.b);
    for (uint32_t i = 0; i < 16; ++i) EXPECT_FLOAT_EQ(t[i][3], float(i) / 15.0f) << "texel " << i;
}

TEST(S3tc, Dxt5AlphaHasEightAndSixValueModes) {
    // alpha0 > alpha1: six interpolated values; otherwise four, then 0 and
    // 255 for codes 6 and 7. Interpolation in llvmpipe's steps of 255/7
    // (36, 72, ... of 256) and 255/5 (51, 102, ...).
    LeBits w;
    w.put(200, 8);
    w.put(100, 8);
    for (uint32_t c = 0; c < 8; ++c) w.put(c, 3);
    const auto t = decode(Format::BC3, w.b);
    const int want8[8] = {200,
                          100,
                          200 + ((-100 * 36) >> 8),
                          200 + ((-100 * 72) >> 8),
                          200 + ((-100 * 109) >> 8),
                          200 + ((-100 * 145) >> 8),
                          200 + ((-100 * 182) >> 8),
                          200 + ((-100 * 218) >> 8)};
    for (uint32_t c = 0; c < 8; ++c) {
        EXPECT_FLOAT_EQ(t[c][3], u8(want8[c])) << "code " << c;
        // (within one step of the specification's ((8 - c) a0 + (c - 1) a1) / 7)
        if (c >= 2) {
            EXPECT_NEAR(want8[c], ((8 - int(c)) * 200 + (int(c) - 1) * 100) / 7.0, 1.0);
        }
    }
    LeBits v;
    v.put(100, 8);
    v.put(200, 8);
    for (uint32_t c = 0; c < 8; ++c) v.put(c, 3);
    const auto u = decode(Format::BC3, v.b);
    EXPECT_FLOAT_EQ(u[2][3], u8(100 + ((100 * 51) >> 8)));
    EXPECT_FLOAT_EQ(u[5][3], u8(100 + ((100 * 204) >> 8)));
    EXPECT_FLOAT_EQ(u[6][3], 0.0f) << "code 6: 0";
    EXPECT_FLOAT_EQ(u[7][3], 1.0f) << "code 7: 255";
}

// ---------------------------------------------------------------- RGTC --

TEST(Rgtc, SignedRedUsesMinusOneAndOneForCodesSixAndSeven) {
    // ARB_texture_compression_rgtc: a signed block with red_0 <= red_1 gives
    // -1.0 and 1.0 for codes 6 and 7; the endpoints are signed bytes read
    // as snorm (-128 is -1 too).
    LeBits w;
    w.put(uint8_t(int8_t(-100)), 8);
    w.put(uint8_t(int8_t(50)), 8);
    for (uint32_t c = 0; c < 8; ++c) w.put(c, 3);
    const auto t = decode(Format::BC4_SNORM, w.b);
    EXPECT_FLOAT_EQ(t[0][0], -100.0f / 127.0f);
    EXPECT_FLOAT_EQ(t[1][0], 50.0f / 127.0f);
    EXPECT_FLOAT_EQ(t[6][0], -1.0f);
    EXPECT_FLOAT_EQ(t[7][0], 1.0f);
    EXPECT_FLOAT_EQ(t[0][1], 0.0f) << "RED: green 0";
    EXPECT_FLOAT_EQ(t[0][3], 1.0f) << "alpha 1";
    // RG: the second block is green.
    Block rg{};
    rg[0] = 10, rg[1] = 20, rg[8] = 30, rg[9] = 40;
    const auto g = decode(Format::BC5, rg);
    EXPECT_FLOAT_EQ(g[0][0], u8(10));
    EXPECT_FLOAT_EQ(g[0][1], u8(30));
    EXPECT_FLOAT_EQ(g[0][2], 0.0f);
}

// ----------------------------------------------------------- ETC2 / EAC --

TEST(Etc2, IndividualModeHasTwoFourBitColoursSideBySide) {
    // C.1.1: diff bit 33 = 0: R1 63..60, R2 59..56 (G and B likewise), four
    // bits extended as (x << 4) | x; table codewords 39..37 and 36..34; flip
    // bit 32 = 0: subblock 1 is columns 0-1. Pixel index 0 adds the table's
    // small positive modifier (table 0: +2), index 3 its large negative (-8).
    Block b{};
    be_put(b, 0, 63, 60, 0x8);  // R1 = 0x88
    be_put(b, 0, 59, 56, 0x2);  // R2 = 0x22
    be_put(b, 0, 39, 37, 0);
    be_put(b, 0, 36, 34, 1);  // table 1: 5, 17
    etc_index(b, 0, 1, 2, 3);
    etc_index(b, 0, 3, 3, 1);
    const auto t = decode(Format::ETC2_RGB8, b);
    expect_texel(t[0], {u8(0x88 + 2), u8(2), u8(2), 1}, "(0,0): subblock 1, +2");
    expect_texel(t[2 * 4 + 1], {u8(0x88 - 8), 0, 0, 1}, "(1,2): subblock 1, -8 (clamped)");
    expect_texel(t[3 * 4 + 3], {u8(0x22 + 17), u8(17), u8(17), 1}, "(3,3): subblock 2, +17");
}

TEST(Etc2, TModeAndHModeAndPlanarModeAreTheDifferentialOverflows) {
    // C.1.2: in differential mode (bit 33 = 1) R + dR outside 0..31 selects
    // T mode, else G + dG outside selects H mode, else B + dB planar mode.
    {
        // T: R = 31, dR = +1 (bits 58..56 = 001). Colours R1 (60..59,
        // 57..56), G1, B1 and R2, G2, B2 in 4 bits; distance index 35..34, 32.
        Block b{};
        be_put(b, 0, 33, 33, 1);
        be_put(b, 0, 63, 59, 31);
        be_put(b, 0, 58, 56, 1);     // also R1's low bits 57..56 = 01
        be_put(b, 0, 60, 59, 0b11);  // R1 = 1101
        be_put(b, 0, 55, 52, 0x2);
        be_put(b, 0, 51, 48, 0x3);
        be_put(b, 0, 47, 44, 0x8);
        be_put(b, 0, 43, 40, 0x8);
        be_put(b, 0, 39, 36, 0x8);
        be_put(b, 0, 35, 34, 0b01);
        be_put(b, 0, 32, 32, 1);  // distance index 3: 16
        etc_index(b, 0, 0, 1, 1);
        etc_index(b, 0, 0, 2, 2);
        etc_index(b, 0, 0, 3, 3);
        const auto t = decode(Format::ETC2_RGB8, b);
        expect_texel(t[0], {u8(0xDD), u8(0x22), u8(0x33), 1}, "T paint 0: colour 1");
        expect_texel(t[4], {u8(0x88 + 16), u8(0x88 + 16), u8(0x88 + 16), 1}, "T paint 1: c2 + d");
        expect_texel(t[8], {u8(0x88), u8(0x88), u8(0x88), 1}, "T paint 2: c2");
        expect_texel(t[12], {u8(0x88 - 16), u8(0x88 - 16), u8(0x88 - 16), 1}, "T paint 3: c2 - d");
    }
    {
        // H: R in range, G = 31, dG = +1. Paint colours c1 + d, c1 - d,
        // c2 + d, c2 - d; the distance index's low bit is c1 >= c2.
        Block b{};
        be_put(b, 0, 33, 33, 1);
        be_put(b, 0, 63, 59, 4);
        be_put(b, 0, 58, 56, 0);  // dR 0 (and G1's top bits 0)
        be_put(b, 0, 55, 51, 31);
        be_put(b, 0, 50, 48, 1);  // G overflows
        // R1 62..59 = 0b1000 (the R field above gives 0b0100 at 63..59: bits 62..59 = 0100)
        be_put(b, 0, 46, 43, 0x2);  // R2
        be_put(b, 0, 42, 39, 0x2);  // G2
        be_put(b, 0, 38, 35, 0x2);  // B2
        be_put(b, 0, 34, 34, 0);
        be_put(b, 0, 32, 32, 0);
        etc_index(b, 0, 0, 1, 1);
        etc_index(b, 0, 0, 2, 2);
        const auto t = decode(Format::ETC2_RGB8, b);
        // c1: R1 = bits 62..59 = 0b0100 -> 0x44; G1 = bits 58..56 (000) << 1 | bit 52
        // (G's bit 52 = 1 from 31 at 55..51) = 1 -> 0x11; B1 = bit 51 (1) << 3 | bits
        // 49..47 (0 1 0 from dG 001 at 50..48 and B at 47) = 0b1010 -> 0xAA.
        const int r1 = 0x44, g1 = 0x11, b1 = 0xAA;
        const int v1 = 0x4 << 8 | 0x1 << 4 | 0xA, v2 = 0x222;
        const int d = v1 >= v2 ? 6 : 3;  // distance index 0b00x: 3 or 6
        expect_texel(t[0], {u8(r1 + d), u8(g1 + d), u8(b1 + d), 1}, "H paint 0");
        expect_texel(t[4], {u8(r1 - d), u8(g1 - d), u8(b1 - d), 1}, "H paint 1");
        expect_texel(t[8], {u8(0x22 + d), u8(0x22 + d), u8(0x22 + d), 1}, "H paint 2");
    }
    {
        // Planar: R, G in range, B = 31 + 1. Origin, horizontal and vertical
        // colours (RGB 676, 676, 676 bits); texel (x, y) = (x (H - O) + y (V - O)
        // + 4 O + 2) >> 2.
        Block b{};
        be_put(b, 0, 33, 33, 1);
        be_put(b, 0, 63, 59, 0);
        be_put(b, 0, 55, 51, 0);
        be_put(b, 0, 47, 43, 31);
        be_put(b, 0, 42, 40, 1);
        be_put(b, 0, 62, 57, 0);  // RO = 0
        be_put(b, 0, 38, 34, 0b10000);
        be_put(b, 0, 32, 32, 0);     // RH = 0b100000 = 32 -> 130
        be_put(b, 0, 18, 13, 0x3F);  // RV = 63 -> 255
        const auto t = decode(Format::ETC2_RGB8, b);
        const int ro = 0, rh = (32 << 2) | (32 >> 4), rv = 255;
        auto r = [&](int x, int y) {
            return std::clamp((x * (rh - ro) + y * (rv - ro) + 4 * ro + 2) >> 2, 0, 255);
        };
        EXPECT_FLOAT_EQ(t[0][0], u8(r(0, 0)));
        EXPECT_FLOAT_EQ(t[3][0], u8(r(3, 0)));
        EXPECT_FLOAT_EQ(t[3 * 4 + 2][0], u8(r(2, 3)));
        EXPECT_FLOAT_EQ(t[5][3], 1.0f) << "planar is opaque";
    }
}

TEST(Etc2, PunchthroughAlphaMakesIndexTwoTransparent) {
    // C.1.3: with RGB8_PUNCHTHROUGH_ALPHA1 bit 33 is "opaque"; clear, in
    // differential mode pixel index 2 is transparent black and the small
    // modifiers are 0.
    Block b{};
    be_put(b, 0, 63, 59, 16);  // R = 16 -> 132, dR = 0
    be_put(b, 0, 39, 37, 2);   // table 2: 9, 29
    etc_index(b, 0, 0, 1, 1);
    etc_index(b, 0, 0, 2, 2);
    const auto t = decode(Format::ETC2_RGB8A1, b);
    expect_texel(t[0], {u8(132), 0, 0, 1}, "index 0: modifier 0");
    expect_texel(t[4], {u8(132 + 29), u8(29), u8(29), 1}, "index 1: +29");
    expect_texel(t[8], {0, 0, 0, 0}, "index 2: transparent");
    be_put(b, 0, 33, 33, 1);  // opaque: ordinary differential mode
    const auto o = decode(Format::ETC2_RGB8A1, b);
    expect_texel(o[0], {u8(132 + 9), u8(9), u8(9), 1}, "opaque, index 0: +9");
    expect_texel(o[8], {u8(132 - 9), 0, 0, 1}, "opaque, index 2: -9");
}

TEST(Eac, AlphaAndElevenBitChannels) {
    // C.1.4: alpha = clamp(base + modifier * multiplier) (table 0:
    // -3 -6 -9 -15 2 5 8 14), 3-bit indices from bit 47 down, column by column.
    Block b{};
    be_put(b, 0, 63, 56, 100);
    be_put(b, 0, 55, 52, 3);
    be_put(b, 0, 51, 48, 0);
    be_put(b, 0, 47, 45, 7);  // texel (0,0): +14
    be_put(b, 0, 44, 42, 3);  // texel (0,1): -15
    const auto t = decode(Format::ETC2_RGBA8, b);
    EXPECT_FLOAT_EQ(t[0][3], u8(100 + 14 * 3));
    EXPECT_FLOAT_EQ(t[4][3], u8(100 - 15 * 3));
    // C.1.5: R11 unsigned = clamp(base * 8 + 4 + modifier * multiplier * 8),
    // 11 bits, widened to 16 by replicating the top bits.
    const auto r = decode(Format::EAC_R11, b);
    const int c0 = 100 * 8 + 4 + 14 * 3 * 8;
    EXPECT_FLOAT_EQ(r[0][0], float((c0 << 5) | (c0 >> 6)) / 65535.0f);
    // A zero multiplier counts as 1/8: base * 8 + 4 + modifier.
    be_put(b, 0, 55, 52, 0);
    const auto z = decode(Format::EAC_R11, b);
    const int c1 = 100 * 8 + 4 + 14;
    EXPECT_FLOAT_EQ(z[0][0], float((c1 << 5) | (c1 >> 6)) / 65535.0f);
    // Signed: base * 8 + modifier * multiplier * 8 in -1023..1023.
    Block s{};
    be_put(s, 0, 63, 56, uint8_t(int8_t(-100)));
    be_put(s, 0, 55, 52, 1);
    be_put(s, 0, 47, 45, 3);  // -15
    const auto sn = decode(Format::EAC_R11_SNORM, s);
    const int v = -(100 * 8 + 15 * 8), a = -v;
    EXPECT_FLOAT_EQ(sn[0][0], -float((a << 5) | (a >> 5)) / 32767.0f);
}

// ---------------------------------------------------------------- BPTC --

TEST(Bc7, ModeSixInterpolatesSevenBitEndpointsWithPBits) {
    // Mode 6: 7 mode bits (0000001), R0 R1 G0 G1 B0 B1 A0 A1 in 7 bits,
    // P0 P1, then 4-bit indices (texel 0, the anchor, 3 bits). Each endpoint
    // is (value << 1 | P) widened to 8 bits; a texel is ((64 - w) E0 + w E1
    // + 32) >> 6 with w from the 4-bit weights (0, 4, 9, ... 64).
    LeBits w;
    w.put(0b1000000, 7);
    for (int c = 0; c < 4; ++c) {
        w.put(0, 7);
        w.put(127, 7);
    }
    w.put(0, 1);
    w.put(1, 1);  // E0 = 0, E1 = 255
    w.put(0, 3);  // texel 0: index 0
    w.put(15, 4);
    w.put(8, 4);  // texels 1 and 2
    const auto t = decode(Format::BC7, w.b);
    expect_texel(t[0], {0, 0, 0, 0}, "index 0");
    expect_texel(t[1], {1, 1, 1, 1}, "index 15");
    const float mid = u8((34 * 255 + 32) >> 6);  // weight 34
    expect_texel(t[2], {mid, mid, mid, mid}, "index 8");
}

TEST(Bc7, ModeFourRotatesAndSelectsItsIndexSets) {
    // Mode 4: 5 mode bits, 2 rotation bits, the index selection bit, colour
    // endpoints in 5 bits, alpha in 6, then 2-bit (31 bits) and 3-bit (47
    // bits) indices. Rotation 1 swaps red and alpha; index selection 1 makes
    // the 3-bit indices the colour's.
    LeBits w;
    w.put(0b10000, 5);
    w.put(1, 2);  // rotation: swap(A, R)
    w.put(1, 1);  // index selection
    for (int c = 0; c < 3; ++c) {
        w.put(0, 5);
        w.put(31, 5);
    }
    w.put(0, 6);
    w.put(63, 6);
    w.put(0, 1);  // texel 0 2-bit index (anchor): 0
    w.put(3, 2);  // texel 1: 3
    for (int i = 2; i < 16; ++i) w.put(0, 2);
    w.put(0, 2);  // texel 0 3-bit index (anchor): 0
    w.put(2, 3);  // texel 1: 2
    const auto t = decode(Format::BC7, w.b);
    // Colour from the 3-bit index 2 (weight 18), alpha from the 2-bit index
    // 3 (weight 64); then red and alpha swap.
    const float c = u8((18 * 255 + 32) >> 6);
    expect_texel(t[1], {1, c, c, c}, "rotated texel 1");
}

TEST(Bc7, AReservedModeIsZero) {
    Block b{};  // low byte 0: "should return 0 for all channels"
    b[5] = 0xff;
    for (const RGBA& t : decode(Format::BC7, b)) expect_texel(t, {0, 0, 0, 0}, "reserved");
}

TEST(Bc6h, ModeThreeUnquantizesTenBitEndpoints) {
    // Mode 3 (0b00011): one subset, untransformed 10-bit endpoints. An
    // unsigned endpoint of all ones unquantizes to 0xFFFF, whose final
    // unquantization (x 31 / 64) is 0x7BFF, the largest finite half, 65504.
    LeBits w;
    w.put(0b00011, 5);
    w.put(1023, 10);  // R0
    w.put(512, 10);   // G0
    w.put(0, 10);     // B0
    w.put(0, 10);     // R1
    w.put(0, 10);     // G1
    w.put(0, 10);     // B1
    w.put(0, 3);      // texel 0 (anchor)
    w.put(15, 4);     // texel 1: E1
    const auto t = decode(Format::BC6H_UF, w.b);
    EXPECT_FLOAT_EQ(t[0][0], 65504.0f);
    // G0 = 512: ((512 << 15) + 0x4000) >> 9 = 32800; x 31 >> 6 = 15887.
    EXPECT_FLOAT_EQ(t[0][1], half_to_float(uint16_t((32800 * 31) >> 6)));
    EXPECT_FLOAT_EQ(t[0][3], 1.0f);
    expect_texel(t[1], {0, 0, 0, 1}, "texel 1: E1 = 0");
}

TEST(Bc6h, ReversedFieldsAndReservedModes) {
    // Mode 11 (0b01011): 12-bit E0 whose bits 10 and 11 come from block
    // bits 43 and 44 in reverse ("R0^10..11": the first bit read is bit 11).
    LeBits w;
    w.put(0b01011, 5);
    w.put(0, 30);  // R0 G0 B0 bits 9..0
    w.put(0, 8);   // R1 (a delta)
    w.put(1, 1);   // block bit 43: R0 bit 11
    w.put(0, 1);   // block bit 44: R0 bit 10
    const auto t = decode(Format::BC6H_UF, w.b);
    // R0 = 2048 of 12 bits: ((2048 << 15) + 0x4000) >> 11 = 32776.
    EXPECT_FLOAT_EQ(t[0][0], half_to_float(uint16_t((32776 * 31) >> 6)));
    // Reserved mode 19 (0b10011): (0, 0, 0, 1).
    Block r{};
    r[0] = 0b10011;
    r[3] = 0xff;
    for (const RGBA& x : decode(Format::BC6H_SF, r)) expect_texel(x, {0, 0, 0, 1}, "reserved");
}

TEST(Bc6h, SignedEndpointsKeepTheirSign) {
    // Mode 3 signed: E0 R = -511 (10-bit two's complement 0x201): |x| >=
    // 2^9 - 1 unquantizes to -0x7FFF, and the final step gives
    // (0x7FFF x 31 >> 5) with the sign bit, 0xFBFF: -65504.
    LeBits w;
    w.put(0b00011, 5);
    w.put(0x201, 10);
    const auto t = decode(Format::BC6H_SF, w.b);
    EXPECT_FLOAT_EQ(t[0][0], -65504.0f);
    EXPECT_FLOAT_EQ(t[0][1], 0.0f);
}

// --------------------------------------------------- against llvmpipe --

TEST(Compressed, EveryFormatDecodesAsLlvmpipeBitForBit) {
    // traces/scenes/compressed-formats: 26 textures of random blocks, one
    // per format, drawn texel for pixel with GL_NEAREST (the sRGB ones
    // undecoded, GL_SKIP_DECODE_EXT). Every byte of every drawn frame equals
    // llvmpipe's.
    const auto trace = test::source_dir() / "traces" / "scenes" / "compressed-formats.trace";
    struct Collect final : func::FrameSink {
        std::vector<func::Image> frames;
        void frame(uint32_t, func::Image img) override { frames.push_back(std::move(img)); }
    } frames;
    app::SimulationOptions o;
    o.trace = trace.string();
    config::set(o.config, "sim.fidelity=functional");
    o.frame_sink = &frames;
    app::Simulation(std::move(o)).run();
    ASSERT_EQ(frames.frames.size(), 3u);
    for (uint32_t i = 1; i < 3; ++i) {
        const func::Image lp = func::read_png(
            (trace.parent_path() / "compressed-formats" / "llvmpipe" / app::frame_name(i))
                .string());
        ASSERT_EQ(lp.rgb.size(), frames.frames[i].rgb.size());
        size_t differ = 0;
        for (size_t k = 0; k < lp.rgb.size(); ++k) differ += lp.rgb[k] != frames.frames[i].rgb[k];
        EXPECT_EQ(differ, 0u) << "frame " << i << ": " << differ << " bytes differ from llvmpipe";
    }
}
