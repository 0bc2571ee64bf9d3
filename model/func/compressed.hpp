#pragma once

// Decoding the block-compressed texture formats: one 4x4 block of 8 or 16
// bytes into its 16 texels, as the texture unit's decompressor does after
// the block has come through the texture caches.
//
// - S3TC (EXT_texture_compression_s3tc, EXT_texture_sRGB): DXT1 RGB and
//   RGBA, DXT3, DXT5.
// - RGTC (ARB_texture_compression_rgtc): RED_RGTC1 and RG_RGTC2, unsigned
//   and signed.
// - BPTC (ARB_texture_compression_bptc): BC7 (RGBA unorm, sRGB) and BC6H
//   (RGB float, unsigned and signed).
// - ETC2 / EAC (OpenGL ES 3.2, Appendix C; ETC1 decodes as ETC2 RGB8).
//
// S3TC and RGTC leave the interpolation's rounding to the implementation
// (their specifications give the weights as real fractions); this decoder
// rounds as llvmpipe's, so that a frame matches it bit for bit. BPTC and
// ETC2 / EAC define every step in integers, and are decoded exactly so.

#include <cstdint>

#include "func/texel.hpp"
#include "gcs/formats.hpp"

namespace gpusim::func {

inline constexpr uint32_t kBlockTexels = 16;

// The block's texels, row by row (texel (x, y) at y * 4 + x), as stored:
// the sRGB formats give the encoded values (sampling converts them), the
// signed formats values in [-1, 1], BC6H its floats.
void decode_block(gcs::Format f, const uint8_t* block, RGBA out[kBlockTexels]);

}  // namespace gpusim::func
