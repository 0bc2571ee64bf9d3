#pragma once

// Decoding and encoding texels of every surface format, to and from RGBA
// float. Unsigned-normalized channels convert as GL ES 3.2 §2.3.5 says:
// c / (2^b - 1) when read, round(clamp(f, 0, 1) * (2^b - 1)) when written.

#include <array>
#include <cmath>
#include <cstdint>

#include "common/half.hpp"
#include "gcs/formats.hpp"

namespace gpusim::func {

using RGBA = std::array<float, 4>;

// Colour formats: how a texture lookup sees the texel (L8 is (L, L, L, 1),
// A8 is (0, 0, 0, A), depth formats are (d, d, d, 1)).
RGBA decode(gcs::Format f, const uint8_t* p);
// Colour formats only; channels the format lacks are dropped.
void encode(gcs::Format f, const RGBA& c, uint8_t* p);
// SRGBA8 stores r, g, b sRGB-encoded: decode() and encode() give and take the
// stored values; sampling converts them with srgb_to_linear, and the ROP with
// both when GL_FRAMEBUFFER_SRGB is on.
float srgb_to_linear(float c);
float linear_to_srgb(float l);

// An unsigned-normalized channel of `max` = 2^b - 1: v / max read
// (§2.3.5.1), round(clamp(f, 0, 1) * max) written (§2.3.5.2). Inline, with
// the 8-bit channel and the D24 and D16 depths as decode() and read_depth()
// read them, for the ROP's per-pixel paths (the format switch and an RGBA
// returned through memory cost more than a blend).
inline float unorm_of(uint32_t v, uint32_t max) {
    return static_cast<float>(v) / static_cast<float>(max);
}
inline uint32_t to_unorm_of(float f, uint32_t max) {
    if (!(f > 0.0f)) return 0;  // also NaN
    if (f >= 1.0f) return max;
    return static_cast<uint32_t>(std::lrintf(f * static_cast<float>(max)));
}
inline float unorm8(uint8_t v) {
    return unorm_of(v, 255);
}
inline uint8_t to_unorm8(float f) {
    return static_cast<uint8_t>(to_unorm_of(f, 255));
}
inline float depth24(const uint8_t* p) {
    return unorm_of(uint32_t(p[0]) | uint32_t(p[1]) << 8 | uint32_t(p[2]) << 16, 0xffffff);
}
inline float depth16(const uint8_t* p) {
    return unorm_of(uint32_t(p[0]) | uint32_t(p[1]) << 8, 0xffff);
}

// Depth and stencil as stored. Depth is returned as a float in [0, 1].
float read_depth(gcs::Format f, const uint8_t* p);
// The depth value quantized to the format, as a float in [0, 1] (what a
// later read returns), and its bits written.
void write_depth(gcs::Format f, float z, uint8_t* p);
float quantize_depth(gcs::Format f, float z);
uint8_t read_stencil(gcs::Format f, const uint8_t* p);
void write_stencil(gcs::Format f, uint8_t s, uint8_t* p);
// The smallest depth difference the format resolves (polygon offset's r).
float depth_resolution(gcs::Format f);
uint32_t stencil_bits(gcs::Format f);

using gpusim::float_to_half;
using gpusim::half_to_float;

}  // namespace gpusim::func
