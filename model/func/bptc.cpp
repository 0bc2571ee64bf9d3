// BPTC (ARB_texture_compression_bptc; the Khronos Data Format
// Specification, "BPTC Compressed Texture Image Formats"): BC7, RGBA
// unorm in eight modes, and BC6H, RGB half float in fourteen. Every step is
// integer arithmetic defined by the specification.

#include <array>
#include <cstdint>
#include <string_view>

#include "common/half.hpp"
#include "func/compressed.hpp"

namespace gpusim::func {

using gcs::Format;

namespace {

// The 128 bits of a block, read from bit 0 upwards (little-endian).
class Bits {
  public:
    explicit Bits(const uint8_t* b) {
        for (int i = 7; i >= 0; --i) lo_ = (lo_ << 8) | b[i];
        for (int i = 15; i >= 8; --i) hi_ = (hi_ << 8) | b[i];
    }
    uint32_t bit(uint32_t i) const {
        return uint32_t(i < 64 ? (lo_ >> i) & 1 : (hi_ >> (i - 64)) & 1);
    }
    uint32_t read(uint32_t n) {
        uint32_t v = 0;
        for (uint32_t k = 0; k < n; ++k) v |= bit(pos_++) << k;
        return v;
    }
    uint32_t pos() const { return pos_; }
    void seek(uint32_t p) { pos_ = p; }

  private:
    uint64_t lo_ = 0, hi_ = 0;
    uint32_t pos_ = 0;
};

// The partition tables: two subsets one bit per texel (texel i at bit i),
// three subsets two bits per texel (at bits 2i, 2i + 1).
constexpr std::array<uint16_t, 64> kPartition2 = {
    0xcccc, 0x8888, 0xeeee, 0xecc8, 0xc880, 0xfeec, 0xfec8, 0xec80, 0xc800, 0xffec, 0xfe80,
    0xe800, 0xffe8, 0xff00, 0xfff0, 0xf000, 0xf710, 0x008e, 0x7100, 0x08ce, 0x008c, 0x7310,
    0x3100, 0x8cce, 0x088c, 0x3110, 0x6666, 0x366c, 0x17e8, 0x0ff0, 0x718e, 0x399c, 0xaaaa,
    0xf0f0, 0x5a5a, 0x33cc, 0x3c3c, 0x55aa, 0x9696, 0xa55a, 0x73ce, 0x13c8, 0x324c, 0x3bdc,
    0x6996, 0xc33c, 0x9966, 0x0660, 0x0272, 0x04e4, 0x4e40, 0x2720, 0xc936, 0x936c, 0x39c6,
    0x639c, 0x9336, 0x9cc6, 0x817e, 0xe718, 0xccf0, 0x0fcc, 0x7744, 0xee22};
constexpr std::array<uint32_t, 64> kPartition3 = {
    0xaa685050, 0x6a5a5040, 0x5a5a4200, 0x5450a0a8, 0xa5a50000, 0xa0a05050, 0x5555a0a0, 0x5a5a5050,
    0xaa550000, 0xaa555500, 0xaaaa5500, 0x90909090, 0x94949494, 0xa4a4a4a4, 0xa9a59450, 0x2a0a4250,
    0xa5945040, 0x0a425054, 0xa5a5a500, 0x55a0a0a0, 0xa8a85454, 0x6a6a4040, 0xa4a45000, 0x1a1a0500,
    0x0050a4a4, 0xaaa59090, 0x14696914, 0x69691400, 0xa08585a0, 0xaa821414, 0x50a4a450, 0x6a5a0200,
    0xa9a58000, 0x5090a0a8, 0xa8a09050, 0x24242424, 0x00aa5500, 0x24924924, 0x24499224, 0x50a50a50,
    0x500aa550, 0xaaaa4444, 0x66660000, 0xa5a0a5a0, 0x50a050a0, 0x69286928, 0x44aaaa44, 0x66666600,
    0xaa444444, 0x54a854a8, 0x95809580, 0x96969600, 0xa85454a8, 0x80959580, 0xaa141414, 0x96960000,
    0xaaaa1414, 0xa05050a0, 0xa0a5a5a0, 0x96000000, 0x40804080, 0xa9a8a9a8, 0xaaaaaa44, 0x2a4a5254};
// Anchor texels (their index has one bit less): the second subset of two,
// and the second and third of three.
constexpr std::array<uint8_t, 64> kAnchor2 = {
    15, 15, 15, 15, 15, 15, 15, 15, 15, 15, 15, 15, 15, 15, 15, 15, 15, 2,  8, 2, 2, 8,
    8,  15, 2,  8,  2,  2,  8,  8,  2,  2,  15, 15, 6,  8,  2,  8,  15, 15, 2, 8, 2, 2,
    2,  15, 15, 6,  6,  2,  6,  8,  15, 15, 2,  2,  15, 15, 15, 15, 15, 2,  2, 15};
constexpr std::array<uint8_t, 64> kAnchor3a = {
    3,  3,  15, 15, 8, 3,  15, 15, 8,  8,  6, 6,  6, 5,  3, 3,  3,  3,  8,  15, 3,  3,
    6,  10, 5,  8,  8, 6,  8,  5,  15, 15, 8, 15, 3, 5,  6, 10, 8,  15, 15, 3,  15, 5,
    15, 15, 15, 15, 3, 15, 5,  5,  5,  8,  5, 10, 5, 10, 8, 13, 15, 12, 3,  3};
constexpr std::array<uint8_t, 64> kAnchor3b = {
    15, 8, 8, 3,  15, 15, 3,  8,  15, 15, 15, 15, 15, 15, 15, 8,  15, 8,  15, 3,  15, 8,
    15, 8, 3, 15, 6,  10, 15, 15, 10, 8,  15, 3,  15, 10, 10, 8,  9,  10, 6,  15, 8,  15,
    3,  6, 6, 8,  15, 3,  15, 15, 15, 15, 15, 15, 15, 15, 15, 15, 3,  15, 15, 8};
// Interpolation factors in 1/64 for 2-, 3- and 4-bit indices.
constexpr uint8_t kWeights2[4] = {0, 21, 43, 64};
constexpr uint8_t kWeights3[8] = {0, 9, 18, 27, 37, 46, 55, 64};
constexpr uint8_t kWeights4[16] = {0, 4, 9, 13, 17, 21, 26, 30, 34, 38, 43, 47, 51, 55, 60, 64};

const uint8_t* weights(uint32_t bits) {
    return bits == 2 ? kWeights2 : bits == 3 ? kWeights3 : kWeights4;
}
inline int interpolate(int e0, int e1, uint32_t w) {
    return ((64 - int(w)) * e0 + int(w) * e1 + 32) >> 6;
}

uint32_t subset_of(uint32_t subsets, uint32_t partition, uint32_t texel) {
    if (subsets == 2) return (kPartition2[partition] >> texel) & 1;
    if (subsets == 3) return (kPartition3[partition] >> (2 * texel)) & 3;
    return 0;
}
bool is_anchor(uint32_t subsets, uint32_t partition, uint32_t texel) {
    if (texel == 0) return true;
    if (subsets == 2) return texel == kAnchor2[partition];
    if (subsets == 3) return texel == kAnchor3a[partition] || texel == kAnchor3b[partition];
    return false;
}

// ----------------------------------------------------------------- BC7 --

struct Bc7Mode {
    uint8_t subsets, partition_bits, rotation_bits, index_select_bits, color_bits, alpha_bits,
        endpoint_pbits, shared_pbits, index_bits, index2_bits;
};
constexpr Bc7Mode kBc7Modes[8] = {{3, 4, 0, 0, 4, 0, 1, 0, 3, 0}, {2, 6, 0, 0, 6, 0, 0, 1, 3, 0},
                                  {3, 6, 0, 0, 5, 0, 0, 0, 2, 0}, {2, 6, 0, 0, 7, 0, 1, 0, 2, 0},
                                  {1, 0, 2, 1, 5, 6, 0, 0, 2, 3}, {1, 0, 2, 0, 7, 8, 0, 0, 2, 2},
                                  {1, 0, 0, 0, 7, 7, 1, 0, 4, 0}, {2, 6, 0, 0, 5, 5, 1, 0, 2, 0}};

// An n-bit endpoint channel widened to 8 bits, the top bits replicated.
inline int widen(uint32_t v, uint32_t n) {
    if (n >= 8) return int(v);
    v <<= 8 - n;
    return int(v | (v >> n));
}

void decode_bc7(const uint8_t* block, RGBA out[kBlockTexels]) {
    if (block[0] == 0) {  // reserved: every channel of every texel 0
        for (uint32_t i = 0; i < kBlockTexels; ++i) out[i] = {0, 0, 0, 0};
        return;
    }
    uint32_t m = 0;
    while (!((block[0] >> m) & 1)) ++m;
    const Bc7Mode& md = kBc7Modes[m];
    Bits b(block);
    b.read(m + 1);
    const uint32_t partition = b.read(md.partition_bits);
    const uint32_t rotation = b.read(md.rotation_bits);
    const uint32_t index_select = b.read(md.index_select_bits);
    const uint32_t ns = md.subsets;
    uint32_t ep[3][2][4] = {};  // [subset][endpoint][channel], as read
    for (uint32_t c = 0; c < 3; ++c)
        for (uint32_t s = 0; s < ns; ++s)
            for (uint32_t e = 0; e < 2; ++e) ep[s][e][c] = b.read(md.color_bits);
    if (md.alpha_bits)
        for (uint32_t s = 0; s < ns; ++s)
            for (uint32_t e = 0; e < 2; ++e) ep[s][e][3] = b.read(md.alpha_bits);
    uint32_t pbit[3][2] = {};
    if (md.endpoint_pbits)
        for (uint32_t s = 0; s < ns; ++s)
            for (uint32_t e = 0; e < 2; ++e) pbit[s][e] = b.read(1);
    if (md.shared_pbits)
        for (uint32_t s = 0; s < ns; ++s) pbit[s][0] = pbit[s][1] = b.read(1);
    const bool has_p = md.endpoint_pbits || md.shared_pbits;
    int ends[3][2][4];
    for (uint32_t s = 0; s < ns; ++s)
        for (uint32_t e = 0; e < 2; ++e)
            for (uint32_t c = 0; c < 4; ++c) {
                const uint32_t n = c < 3 ? md.color_bits : md.alpha_bits;
                if (n == 0) {
                    ends[s][e][c] = 255;
                    continue;
                }
                const uint32_t v = has_p ? (ep[s][e][c] << 1) | pbit[s][e] : ep[s][e][c];
                ends[s][e][c] = widen(v, has_p ? n + 1 : n);
            }
    uint32_t idx[kBlockTexels], idx2[kBlockTexels] = {};
    for (uint32_t i = 0; i < kBlockTexels; ++i)
        idx[i] = b.read(md.index_bits - (is_anchor(ns, partition, i) ? 1 : 0));
    if (md.index2_bits)
        for (uint32_t i = 0; i < kBlockTexels; ++i) idx2[i] = b.read(md.index2_bits - (i == 0));
    for (uint32_t i = 0; i < kBlockTexels; ++i) {
        const uint32_t s = subset_of(ns, partition, i);
        uint32_t ci = idx[i], cbits = md.index_bits, ai = idx[i], abits = md.index_bits;
        if (md.index2_bits) {
            ai = idx2[i];
            abits = md.index2_bits;
            if (index_select) {
                std::swap(ci, ai);
                std::swap(cbits, abits);
            }
        }
        int px[4];
        for (uint32_t c = 0; c < 3; ++c)
            px[c] = interpolate(ends[s][0][c], ends[s][1][c], weights(cbits)[ci]);
        px[3] = interpolate(ends[s][0][3], ends[s][1][3], weights(abits)[ai]);
        if (rotation) std::swap(px[3], px[rotation - 1]);
        for (uint32_t c = 0; c < 4; ++c) out[i][c] = float(px[c]) / 255.0f;
    }
}

// ---------------------------------------------------------------- BC6H --

struct Bc6Mode {
    uint8_t number;
    bool transformed;
    uint8_t partition_bits, endpoint_bits;
    uint8_t delta_bits[3];
    // The block's fields from bit 0 up, the Data Format Specification's
    // block descriptions: "name hi lo" entries where the first bit read
    // goes to bit lo and the next towards hi (a reversed field has lo > hi).
    std::string_view layout;
};

constexpr Bc6Mode kBc6Modes[] = {
    {0,
     true,
     5,
     10,
     {5, 5, 5},
     "m 1 0 g2 4 4 b2 4 4 b3 4 4 r0 9 0 g0 9 0 b0 9 0 r1 4 0 g3 4 4 g2 3 0 g1 4 0 b3 0 0 g3 3 0 "
     "b1 4 0 b3 1 1 b2 3 0 r2 4 0 b3 2 2 r3 4 0 b3 3 3 pb 4 0"},
    {1,
     true,
     5,
     7,
     {6, 6, 6},
     "m 1 0 g2 5 5 g3 4 4 g3 5 5 r0 6 0 b3 0 0 b3 1 1 b2 4 4 g0 6 0 b2 5 5 b3 2 2 g2 4 4 b0 6 0 "
     "b3 3 3 b3 5 5 b3 4 4 r1 5 0 g2 3 0 g1 5 0 g3 3 0 b1 5 0 b2 3 0 r2 5 0 r3 5 0 pb 4 0"},
    {2,
     true,
     5,
     11,
     {5, 4, 4},
     "m 4 0 r0 9 0 g0 9 0 b0 9 0 r1 4 0 r0 10 10 g2 3 0 g1 3 0 g0 10 10 b3 0 0 g3 3 0 b1 3 0 "
     "b0 10 10 b3 1 1 b2 3 0 r2 4 0 b3 2 2 r3 4 0 b3 3 3 pb 4 0"},
    {6,
     true,
     5,
     11,
     {4, 5, 4},
     "m 4 0 r0 9 0 g0 9 0 b0 9 0 r1 3 0 r0 10 10 g3 4 4 g2 3 0 g1 4 0 g0 10 10 g3 3 0 b1 3 0 "
     "b0 10 10 b3 1 1 b2 3 0 r2 3 0 b3 0 0 b3 2 2 r3 3 0 g2 4 4 b3 3 3 pb 4 0"},
    {10,
     true,
     5,
     11,
     {4, 4, 5},
     "m 4 0 r0 9 0 g0 9 0 b0 9 0 r1 3 0 r0 10 10 b2 4 4 g2 3 0 g1 3 0 g0 10 10 b3 0 0 g3 3 0 "
     "b1 4 0 b0 10 10 b2 3 0 r2 3 0 b3 1 1 b3 2 2 r3 3 0 b3 4 4 b3 3 3 pb 4 0"},
    {14,
     true,
     5,
     9,
     {5, 5, 5},
     "m 4 0 r0 8 0 b2 4 4 g0 8 0 g2 4 4 b0 8 0 b3 4 4 r1 4 0 g3 4 4 g2 3 0 g1 4 0 b3 0 0 g3 3 0 "
     "b1 4 0 b3 1 1 b2 3 0 r2 4 0 b3 2 2 r3 4 0 b3 3 3 pb 4 0"},
    {18,
     true,
     5,
     8,
     {6, 5, 5},
     "m 4 0 r0 7 0 g3 4 4 b2 4 4 g0 7 0 b3 2 2 g2 4 4 b0 7 0 b3 3 3 b3 4 4 r1 5 0 g2 3 0 g1 4 0 "
     "b3 0 0 g3 3 0 b1 4 0 b3 1 1 b2 3 0 r2 5 0 r3 5 0 pb 4 0"},
    {22,
     true,
     5,
     8,
     {5, 6, 5},
     "m 4 0 r0 7 0 b3 0 0 b2 4 4 g0 7 0 g2 5 5 g2 4 4 b0 7 0 g3 5 5 b3 4 4 r1 4 0 g3 4 4 g2 3 0 "
     "g1 5 0 g3 3 0 b1 4 0 b3 1 1 b2 3 0 r2 4 0 b3 2 2 r3 4 0 b3 3 3 pb 4 0"},
    {26,
     true,
     5,
     8,
     {5, 5, 6},
     "m 4 0 r0 7 0 b3 1 1 b2 4 4 g0 7 0 b2 5 5 g2 4 4 b0 7 0 b3 5 5 b3 4 4 r1 4 0 g3 4 4 g2 3 0 "
     "g1 4 0 b3 0 0 g3 3 0 b1 5 0 b2 3 0 r2 4 0 b3 2 2 r3 4 0 b3 3 3 pb 4 0"},
    {30,
     false,
     5,
     6,
     {6, 6, 6},
     "m 4 0 r0 5 0 g3 4 4 b3 0 0 b3 1 1 b2 4 4 g0 5 0 g2 5 5 b2 5 5 b3 2 2 g2 4 4 b0 5 0 g3 5 5 "
     "b3 3 3 b3 5 5 b3 4 4 r1 5 0 g2 3 0 g1 5 0 g3 3 0 b1 5 0 b2 3 0 r2 5 0 r3 5 0 pb 4 0"},
    {3, false, 0, 10, {10, 10, 10}, "m 4 0 r0 9 0 g0 9 0 b0 9 0 r1 9 0 g1 9 0 b1 9 0"},
    {7,
     true,
     0,
     11,
     {9, 9, 9},
     "m 4 0 r0 9 0 g0 9 0 b0 9 0 r1 8 0 r0 10 10 g1 8 0 g0 10 10 b1 8 0 b0 10 10"},
    {11,
     true,
     0,
     12,
     {8, 8, 8},
     "m 4 0 r0 9 0 g0 9 0 b0 9 0 r1 7 0 r0 10 11 g1 7 0 g0 10 11 b1 7 0 b0 10 11"},
    {15,
     true,
     0,
     16,
     {4, 4, 4},
     "m 4 0 r0 9 0 g0 9 0 b0 9 0 r1 3 0 r0 10 15 g1 3 0 g0 10 15 b1 3 0 b0 10 15"},
};

inline int sext(uint32_t v, uint32_t bits) {
    const uint32_t m = 1u << (bits - 1);
    v &= (1u << bits) - 1;
    return int(v ^ m) - int(m);
}

int unquantize(int x, uint32_t bits, bool is_signed) {
    if (!is_signed) {
        if (bits >= 15) return x;
        if (x == 0) return 0;
        if (x == int((1u << bits) - 1)) return 0xffff;
        return ((x << 15) + 0x4000) >> (bits - 1);
    }
    if (bits >= 16) return x;
    const bool neg = x < 0;
    if (neg) x = -x;
    int u;
    if (x == 0)
        u = 0;
    else if (x >= int((1u << (bits - 1)) - 1))
        u = 0x7fff;
    else
        u = ((x << 15) + 0x4000) >> (bits - 1);
    return neg ? -u : u;
}

uint16_t finish_unquantize(int i, bool is_signed) {
    if (!is_signed) return uint16_t((i * 31) >> 6);
    return i < 0 ? uint16_t((((-i) * 31) >> 5) | 0x8000) : uint16_t((i * 31) >> 5);
}

void decode_bc6h(const uint8_t* block, bool is_signed, RGBA out[kBlockTexels]) {
    const uint32_t low2 = block[0] & 3;
    const uint32_t number = low2 < 2 ? low2 : block[0] & 31u;
    const Bc6Mode* md = nullptr;
    for (const Bc6Mode& m : kBc6Modes)
        if (m.number == number) md = &m;
    if (!md) {  // reserved modes (19, 23, 27, 31): (0, 0, 0, 1)
        for (uint32_t i = 0; i < kBlockTexels; ++i) out[i] = {0, 0, 0, 1};
        return;
    }
    Bits b(block);
    uint32_t ep[4][3] = {};  // r0 g0 b0 .. r3 g3 b3
    uint32_t partition = 0;
    std::string_view lay = md->layout;
    auto next_word = [&lay]() {
        while (!lay.empty() && lay.front() == ' ') lay.remove_prefix(1);
        size_t n = lay.find(' ');
        std::string_view w = lay.substr(0, n);
        lay.remove_prefix(n == std::string_view::npos ? lay.size() : n);
        return w;
    };
    auto number_of = [](std::string_view w) {
        uint32_t v = 0;
        for (char c : w) v = v * 10 + uint32_t(c - '0');
        return v;
    };
    while (true) {
        const std::string_view name = next_word();
        if (name.empty()) break;
        const uint32_t hi = number_of(next_word()), lo = number_of(next_word());
        uint32_t* dst = nullptr;
        uint32_t dummy = 0;
        if (name == "m")
            dst = &dummy;
        else if (name == "pb")
            dst = &partition;
        else
            dst = &ep[name[1] - '0'][name[0] == 'r' ? 0 : name[0] == 'g' ? 1 : 2];
        const int step = hi >= lo ? 1 : -1;
        for (int k = int(lo);; k += step) {
            *dst |= b.read(1) << k;
            if (k == int(hi)) break;
        }
    }
    const uint32_t ns = md->partition_bits ? 2 : 1;
    const uint32_t epb = md->endpoint_bits;
    int e[4][3];
    for (uint32_t c = 0; c < 3; ++c) {
        e[0][c] = is_signed ? sext(ep[0][c], epb) : int(ep[0][c]);
        for (uint32_t k = 1; k < 2 * ns; ++k) {
            int v;
            if (md->transformed) {
                const int d = sext(ep[k][c], md->delta_bits[c]);
                const uint32_t wrapped = uint32_t(int(ep[0][c]) + d) & ((1u << epb) - 1);
                v = is_signed ? sext(wrapped, epb) : int(wrapped);
            } else {
                v = is_signed ? sext(ep[k][c], epb) : int(ep[k][c]);
            }
            e[k][c] = v;
        }
    }
    for (uint32_t k = 0; k < 2 * ns; ++k)
        for (uint32_t c = 0; c < 3; ++c) e[k][c] = unquantize(e[k][c], epb, is_signed);
    const uint32_t ibits = ns == 1 ? 4 : 3;
    b.seek(ns == 1 ? 65 : 82);
    for (uint32_t i = 0; i < kBlockTexels; ++i) {
        const uint32_t idx = b.read(ibits - (is_anchor(ns, partition, i) ? 1 : 0));
        const uint32_t s = subset_of(ns, partition, i);
        const uint32_t w = weights(ibits)[idx];
        for (uint32_t c = 0; c < 3; ++c)
            out[i][c] = half_to_float(
                finish_unquantize(interpolate(e[2 * s][c], e[2 * s + 1][c], w), is_signed));
        out[i][3] = 1.0f;
    }
}

}  // namespace

void decode_bptc(Format f, const uint8_t* block, RGBA out[kBlockTexels]) {
    if (f == Format::BC6H_UF || f == Format::BC6H_SF)
        decode_bc6h(block, f == Format::BC6H_SF, out);
    else
        decode_bc7(block, out);
}

}  // namespace gpusim::func
