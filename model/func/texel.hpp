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

// One 8-bit unsigned-normalized channel, as decode() and encode() convert
// it (inline, for the ROP's RGBA8 and BGRA8 targets: the format switch and
// an RGBA returned through memory cost more than the blend).
inline float unorm8(uint8_t v) {
    return static_cast<float>(v) / 255.0f;
}
inline uint8_t to_unorm8(float f) {
    if (!(f > 0.0f)) return 0;  // also NaN
    if (f >= 1.0f) return 255;
    return static_cast<uint8_t>(std::lrintf(f * 255.0f));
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
