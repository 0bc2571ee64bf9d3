#include "func/compressed.hpp"

#include <algorithm>
#include <cstring>

#include "common/error.hpp"
#include "common/half.hpp"

namespace gpusim::func {

using gcs::Format;

namespace {

inline float u8f(int v) {
    return static_cast<float>(v) / 255.0f;
}
inline float s8f(int v) {  // a signed normalized byte (GL 4.6 §2.3.5.1: -128 is -1 too)
    return std::max(static_cast<float>(v) / 127.0f, -1.0f);
}
inline uint64_t le64(const uint8_t* p) {
    uint64_t v = 0;
    for (int i = 7; i >= 0; --i) v = (v << 8) | p[i];
    return v;
}
inline uint64_t be64(const uint8_t* p) {
    uint64_t v = 0;
    for (int i = 0; i < 8; ++i) v = (v << 8) | p[i];
    return v;
}

// ---------------------------------------------------------------- S3TC --

// A 5:6:5 colour's channels widened to 8 bits by replicating their top bits.
void expand565(uint32_t c, int rgb[3]) {
    const int r = int(c >> 11) & 31, g = int(c >> 5) & 63, b = int(c) & 31;
    rgb[0] = (r << 3) | (r >> 2);
    rgb[1] = (g << 2) | (g >> 4);
    rgb[2] = (b << 3) | (b >> 2);
}

// The colour block of every S3TC format (EXT_texture_compression_s3tc):
// two 5:6:5 endpoints and sixteen 2-bit codes. color0 > color1, or any
// block of DXT3 / DXT5, has four colours: the endpoints and the two at
// 1/3 and 2/3 between them. Otherwise (DXT1 only) three: the endpoints, their
// average and black, transparent for DXT1 RGBA. The thirds are computed as
// llvmpipe does, c0 + floor(85 (c1 - c0) / 256) and c0 + floor(170 (c1 -
// c0) / 256), and the average rounds up.
void s3tc_colors(const uint8_t* b, bool dxt1, bool dxt1_alpha, RGBA out[16]) {
    const uint32_t c0 = uint32_t(b[0]) | uint32_t(b[1]) << 8, c1 = uint32_t(b[2]) | uint32_t(b[3])
                                                                                        << 8;
    const uint32_t codes =
        uint32_t(b[4]) | uint32_t(b[5]) << 8 | uint32_t(b[6]) << 16 | uint32_t(b[7]) << 24;
    int e0[3], e1[3];
    expand565(c0, e0);
    expand565(c1, e1);
    RGBA pal[4];
    const bool four = !dxt1 || c0 > c1;
    for (size_t k = 0; k < 3; ++k) {
        const int d = e1[k] - e0[k];
        pal[0][k] = u8f(e0[k]);
        pal[1][k] = u8f(e1[k]);
        if (four) {
            pal[2][k] = u8f(e0[k] + ((85 * d) >> 8));
            pal[3][k] = u8f(e0[k] + ((170 * d) >> 8));
        } else {
            pal[2][k] = u8f((e0[k] + e1[k] + 1) >> 1);
            pal[3][k] = 0.0f;
        }
    }
    for (size_t i = 0; i < 4; ++i) pal[i][3] = 1.0f;
    if (!four && dxt1_alpha) pal[3][3] = 0.0f;
    for (uint32_t i = 0; i < 16; ++i) out[i] = pal[(codes >> (2 * i)) & 3];
}

// The interpolated 8-bit channel of DXT5's alpha and RGTC (3-bit codes,
// two endpoints), as llvmpipe computes it: v0 + floor((v1 - v0) w / 256)
// with w the fraction in 1/256 (in six steps of 255/7 when v0 > v1, else
// four of 255/5, then 0 / 255 or -127 / 127 for codes 6 and 7).
void interp8(const uint8_t* b, bool is_signed, int out[16]) {
    const int v0 = is_signed ? int(int8_t(b[0])) : int(b[0]);
    const int v1 = is_signed ? int(int8_t(b[1])) : int(b[1]);
    uint64_t codes = 0;
    for (int i = 7; i >= 2; --i) codes = (codes << 8) | b[i];
    const bool eight = v0 > v1;
    for (uint32_t i = 0; i < 16; ++i) {
        const int c = int(codes >> (3 * i)) & 7;
        int v;
        if (c == 0) {
            v = v0;
        } else if (c == 1) {
            v = v1;
        } else if (eight || c < 6) {
            const int w = eight ? (2331 * (c - 1)) >> 6 : (3264 * (c - 1)) >> 6;
            v = v0 + (((v1 - v0) * w) >> 8);
        } else if (c == 6) {
            v = is_signed ? -127 : 0;
        } else {
            v = is_signed ? 127 : 255;
        }
        out[i] = v;
    }
}

void dxt3_alpha(const uint8_t* b, RGBA out[16]) {
    const uint64_t a = le64(b);
    for (uint32_t i = 0; i < 16; ++i) {
        const int v = int(a >> (4 * i)) & 15;
        out[i][3] = u8f(v | (v << 4));
    }
}

void rgtc_channel(const uint8_t* b, bool is_signed, size_t channel, RGBA out[16]) {
    int v[16];
    interp8(b, is_signed, v);
    for (uint32_t i = 0; i < 16; ++i) out[i][channel] = is_signed ? s8f(v[i]) : u8f(v[i]);
}

// ------------------------------------------------------------ ETC2/EAC --
// OpenGL ES 3.2, Appendix C. Blocks are big-endian 64-bit words; texel
// (x, y) is pixel index x * 4 + y (the pixels run down the columns).

inline int bits(uint64_t w, int hi, int lo) {
    return int((w >> lo) & ((uint64_t(1) << (hi - lo + 1)) - 1));
}
inline int ext4(int v) {
    return (v << 4) | v;
}
inline int ext5(int v) {
    return (v << 3) | (v >> 2);
}
inline int clamp255(int v) {
    return std::clamp(v, 0, 255);
}

// Table C.9: intensity modifiers of individual and differential mode.
constexpr int kEtcModifiers[8][2] = {{2, 8},   {5, 17},  {9, 29},   {13, 42},
                                     {18, 60}, {24, 80}, {33, 106}, {47, 183}};
// Table C.12: the distances of T and H modes.
constexpr int kEtcDistances[8] = {3, 6, 11, 16, 23, 32, 41, 64};

// One ETC2 colour block. `punchthrough`: the RGB8A1 formats, in which bit
// 33 is the opaque flag instead of the differential flag (C.1.3).
void etc2_color(const uint8_t* blk, bool punchthrough, RGBA out[16]) {
    const uint64_t w = be64(blk);
    const bool flag = (w >> 33) & 1;
    const bool diff = punchthrough || flag;
    const bool opaque = !punchthrough || flag;
    const int msb = int(w >> 16) & 0xffff, lsb = int(w) & 0xffff;
    auto index = [&](int p) { return ((msb >> p) & 1) << 1 | ((lsb >> p) & 1); };
    auto put = [&](int p, int r, int g, int b, bool transparent) {
        const int x = p / 4, y = p % 4;
        RGBA& o = out[y * 4 + x];
        if (transparent)
            o = {0, 0, 0, 0};
        else
            o = {u8f(clamp255(r)), u8f(clamp255(g)), u8f(clamp255(b)), 1.0f};
    };
    // Individual and differential modes: two subblocks (side by side, or
    // with the flip bit one above the other), each a base colour plus its
    // table's intensity modifier. With punch-through alpha and the opaque
    // flag clear, index 2 is transparent and the small modifiers are 0
    // (Table C.11).
    auto subblocks = [&](const int base[2][3]) {
        const int table[2] = {bits(w, 39, 37), bits(w, 36, 34)};
        const bool flip = (w >> 32) & 1;
        for (int p = 0; p < 16; ++p) {
            const int x = p / 4, y = p % 4;
            const int sub = flip ? (y >= 2) : (x >= 2);
            const int i = index(p);
            int m = kEtcModifiers[table[sub]][i & 1] * ((i & 2) ? -1 : 1);
            if (!opaque && (i & 1) == 0) m = 0;
            put(p, base[sub][0] + m, base[sub][1] + m, base[sub][2] + m, !opaque && i == 2);
        }
    };
    if (!diff) {  // individual mode: two 4:4:4 base colours
        const int base[2][3] = {
            {ext4(bits(w, 63, 60)), ext4(bits(w, 55, 52)), ext4(bits(w, 47, 44))},
            {ext4(bits(w, 59, 56)), ext4(bits(w, 51, 48)), ext4(bits(w, 43, 40))}};
        return subblocks(base);
    }
    const int r = bits(w, 63, 59), g = bits(w, 55, 51), b = bits(w, 47, 43);
    auto delta = [&](int hi) { return bits(w, hi, hi - 2) - ((w >> hi) & 1 ? 8 : 0); };
    const int r2 = r + delta(58), g2 = g + delta(50), b2 = b + delta(42);
    if (r2 < 0 || r2 > 31) {  // T mode (C.1.2)
        const int c0[3] = {ext4(bits(w, 60, 59) << 2 | bits(w, 57, 56)), ext4(bits(w, 55, 52)),
                           ext4(bits(w, 51, 48))};
        const int c1[3] = {ext4(bits(w, 47, 44)), ext4(bits(w, 43, 40)), ext4(bits(w, 39, 36))};
        const int d = kEtcDistances[bits(w, 35, 34) << 1 | bits(w, 32, 32)];
        for (int p = 0; p < 16; ++p) {
            const int i = index(p);
            const int* c = i == 0 ? c0 : c1;
            const int m = i == 1 ? d : i == 3 ? -d : 0;
            put(p, c[0] + m, c[1] + m, c[2] + m, !opaque && i == 2);
        }
        return;
    }
    if (g2 < 0 || g2 > 31) {  // H mode
        const int r0 = bits(w, 62, 59), g0 = bits(w, 58, 56) << 1 | bits(w, 52, 52),
                  b0 = bits(w, 51, 51) << 3 | bits(w, 49, 47);
        const int r1 = bits(w, 46, 43), g1 = bits(w, 42, 39), b1 = bits(w, 38, 35);
        const int v0 = r0 << 8 | g0 << 4 | b0, v1 = r1 << 8 | g1 << 4 | b1;
        const int d =
            kEtcDistances[bits(w, 34, 34) << 2 | bits(w, 32, 32) << 1 | (v0 >= v1 ? 1 : 0)];
        const int c0[3] = {ext4(r0), ext4(g0), ext4(b0)}, c1[3] = {ext4(r1), ext4(g1), ext4(b1)};
        for (int p = 0; p < 16; ++p) {
            const int i = index(p);
            const int* c = i < 2 ? c0 : c1;
            const int m = (i & 1) ? -d : d;
            put(p, c[0] + m, c[1] + m, c[2] + m, !opaque && i == 2);
        }
        return;
    }
    if (b2 < 0 || b2 > 31) {  // planar mode: always opaque
        auto e6 = [](int v) { return (v << 2) | (v >> 4); };
        auto e7 = [](int v) { return (v << 1) | (v >> 6); };
        const int ro = e6(bits(w, 62, 57)), go = e7(bits(w, 56, 56) << 6 | bits(w, 54, 49)),
                  bo = e6(bits(w, 48, 48) << 5 | bits(w, 44, 43) << 3 | bits(w, 41, 39));
        const int rh = e6(bits(w, 38, 34) << 1 | bits(w, 32, 32)), gh = e7(bits(w, 31, 25)),
                  bh = e6(bits(w, 24, 19));
        const int rv = e6(bits(w, 18, 13)), gv = e7(bits(w, 12, 6)), bv = e6(bits(w, 5, 0));
        for (int y = 0; y < 4; ++y)
            for (int x = 0; x < 4; ++x) {
                auto f = [&](int o, int h, int v) {
                    return clamp255((x * (h - o) + y * (v - o) + 4 * o + 2) >> 2);
                };
                out[y * 4 + x] = {u8f(f(ro, rh, rv)), u8f(f(go, gh, gv)), u8f(f(bo, bh, bv)), 1.0f};
            }
        return;
    }
    // Differential mode: a 5:5:5 base colour and a 3-bit signed delta.
    const int base[2][3] = {{ext5(r), ext5(g), ext5(b)}, {ext5(r2), ext5(g2), ext5(b2)}};
    subblocks(base);
}

// Table C.14: the EAC modifiers.
constexpr int kEacModifiers[16][8] = {
    {-3, -6, -9, -15, 2, 5, 8, 14}, {-3, -7, -10, -13, 2, 6, 9, 12}, {-2, -5, -8, -13, 1, 4, 7, 12},
    {-2, -4, -6, -13, 1, 3, 5, 12}, {-3, -6, -8, -12, 2, 5, 7, 11},  {-3, -7, -9, -11, 2, 6, 8, 10},
    {-4, -7, -8, -11, 3, 6, 7, 10}, {-3, -5, -8, -11, 2, 4, 7, 10},  {-2, -6, -8, -10, 1, 5, 7, 9},
    {-2, -5, -8, -10, 1, 4, 7, 9},  {-2, -4, -8, -10, 1, 3, 7, 9},   {-2, -5, -7, -10, 1, 4, 6, 9},
    {-3, -4, -7, -10, 2, 3, 6, 9},  {-1, -2, -3, -10, 0, 1, 2, 9},   {-4, -6, -8, -9, 3, 5, 7, 8},
    {-3, -5, -7, -9, 2, 4, 6, 8}};

// EAC alpha of RGBA8_ETC2_EAC (C.1.4): 8-bit, base + modifier * multiplier.
void eac_alpha(const uint8_t* blk, RGBA out[16]) {
    const uint64_t w = be64(blk);
    const int base = bits(w, 63, 56), mul = bits(w, 55, 52), table = bits(w, 51, 48);
    for (int p = 0; p < 16; ++p) {
        const int x = p / 4, y = p % 4;
        const int m = kEacModifiers[table][bits(w, 47 - 3 * p, 45 - 3 * p)];
        out[y * 4 + x][3] = u8f(clamp255(base + m * mul));
    }
}

// R11 / RG11 EAC (C.1.5, C.1.6): 11-bit values, unsigned base * 8 + 4 +
// modifier * multiplier * 8 clamped to [0, 2047], signed base * 8 +
// modifier * multiplier * 8 clamped to [-1023, 1023]; a zero multiplier
// counts as 1/8. The values are widened to 16 bits by replicating their
// top bits, as the specification allows and Mesa does, and read as a
// 16-bit normalized channel.
void eac_r11(const uint8_t* blk, bool is_signed, size_t channel, RGBA out[16]) {
    const uint64_t w = be64(blk);
    const int mul = bits(w, 55, 52), table = bits(w, 51, 48);
    int base = bits(w, 63, 56);
    if (is_signed) {
        base = int(int8_t(uint8_t(base)));
        if (base == -128) base = -127;
    }
    for (int p = 0; p < 16; ++p) {
        const int x = p / 4, y = p % 4;
        const int m = kEacModifiers[table][bits(w, 47 - 3 * p, 45 - 3 * p)];
        const int step = mul ? m * mul * 8 : m;
        float v;
        if (is_signed) {
            const int c = std::clamp(base * 8 + step, -1023, 1023);
            const int a = c < 0 ? -c : c;
            const int wide = (a << 5) | (a >> 5);
            v = std::max(float(c < 0 ? -wide : wide) / 32767.0f, -1.0f);
        } else {
            const int c = std::clamp(base * 8 + 4 + step, 0, 2047);
            v = float((c << 5) | (c >> 6)) / 65535.0f;
        }
        out[y * 4 + x][channel] = v;
    }
}

// The one- and two-channel formats (RGTC, R11 / RG11 EAC): a block of 8
// bytes for red, then one for green, over (0, 0, 0, 1).
template <typename Channel>
void channels(const uint8_t* b, size_t count, RGBA out[16], Channel&& decode_channel) {
    for (uint32_t i = 0; i < 16; ++i) out[i] = {0, 0, 0, 1};
    for (size_t c = 0; c < count; ++c) decode_channel(b + 8 * c, c, out);
}

}  // namespace

void decode_bptc(Format f, const uint8_t* block, RGBA out[kBlockTexels]);

void decode_block(Format f, const uint8_t* b, RGBA out[kBlockTexels]) {
    switch (f) {
        case Format::BC1:
        case Format::BC1_SRGB:
            return s3tc_colors(b, true, false, out);
        case Format::BC1A:
        case Format::BC1A_SRGB:
            return s3tc_colors(b, true, true, out);
        case Format::BC2:
        case Format::BC2_SRGB:
            s3tc_colors(b + 8, false, false, out);
            return dxt3_alpha(b, out);
        case Format::BC3:
        case Format::BC3_SRGB: {
            s3tc_colors(b + 8, false, false, out);
            int a[16];
            interp8(b, false, a);
            for (uint32_t i = 0; i < 16; ++i) out[i][3] = u8f(a[i]);
            return;
        }
        case Format::BC4:
        case Format::BC4_SNORM:
        case Format::BC5:
        case Format::BC5_SNORM: {
            const bool sn = f == Format::BC4_SNORM || f == Format::BC5_SNORM;
            return channels(
                b, f == Format::BC5 || f == Format::BC5_SNORM ? 2 : 1, out,
                [sn](const uint8_t* p, size_t c, RGBA* o) { rgtc_channel(p, sn, c, o); });
        }
        case Format::BC6H_UF:
        case Format::BC6H_SF:
        case Format::BC7:
        case Format::BC7_SRGB:
            return decode_bptc(f, b, out);
        case Format::ETC2_RGB8:
        case Format::ETC2_SRGB8:
            return etc2_color(b, false, out);
        case Format::ETC2_RGB8A1:
        case Format::ETC2_SRGB8A1:
            return etc2_color(b, true, out);
        case Format::ETC2_RGBA8:
        case Format::ETC2_SRGBA8:
            etc2_color(b + 8, false, out);
            return eac_alpha(b, out);
        case Format::EAC_R11:
        case Format::EAC_R11_SNORM:
        case Format::EAC_RG11:
        case Format::EAC_RG11_SNORM: {
            const bool sn = f == Format::EAC_R11_SNORM || f == Format::EAC_RG11_SNORM;
            return channels(b, f == Format::EAC_RG11 || f == Format::EAC_RG11_SNORM ? 2 : 1, out,
                            [sn](const uint8_t* p, size_t c, RGBA* o) { eac_r11(p, sn, c, o); });
        }
        default:
            fail("decode_block: {} is not a compressed format", gcs::format_info(f).name);
    }
}

}  // namespace gpusim::func
