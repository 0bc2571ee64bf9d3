#pragma once

// Surface and texel formats as the GPU stores them in memory. The driver
// converts GL upload formats into these; the texture unit and ROP decode them.

#include <cstdint>
#include <string_view>

namespace gpusim::gcs {

enum class Format : uint8_t {
    None = 0,
    RGBA8,    // r, g, b, a bytes
    RGBX8,    // GL_RGB / UNSIGNED_BYTE, padded to 4 bytes as GPUs store it; x reads as 1
    BGRA8,    // b, g, r, a bytes (EXT_texture_format_BGRA8888)
    RGB565,   // 16-bit, r in the top bits
    RGBA4,    // 16-bit, r in the top bits
    RGB5A1,   // 16-bit, r in the top bits, a in bit 0
    LA8,      // luminance, alpha bytes
    L8,       // luminance byte
    A8,       // alpha byte
    RGBA16F,  // 4 x half
    RGBA32F,  // 4 x float
    R11G11B10F,
    D16,     // 16-bit unorm depth
    D24X8,   // 24-bit unorm depth in the low bits, 8 unused
    D24S8,   // 24-bit unorm depth in the low bits, stencil in the top byte
    D32F,    // float depth
    S8,      // stencil byte
    SRGBA8,  // r, g, b sRGB-encoded bytes, a linear (GL_SRGB8_ALPHA8)
    // Block-compressed formats: 4x4 texels per block of 8 or 16 bytes, stored
    // as the application uploaded them. The texture unit reads whole blocks
    // through its caches and decodes them (func/compressed.hpp).
    BC1,       // EXT_texture_compression_s3tc DXT1 RGB: 3-colour mode's fourth code is opaque black
    BC1A,      // DXT1 RGBA: 3-colour mode's fourth code is transparent black
    BC2,       // DXT3: explicit 4-bit alpha
    BC3,       // DXT5: interpolated alpha
    BC1_SRGB,  // EXT_texture_sRGB's S3TC formats: colours sRGB-encoded
    BC1A_SRGB,
    BC2_SRGB,
    BC3_SRGB,
    BC4,        // RGTC1 red, unsigned
    BC4_SNORM,  // RGTC1 red, signed
    BC5,        // RGTC2 red, green, unsigned
    BC5_SNORM,  // RGTC2 red, green, signed
    BC6H_UF,    // BPTC unsigned float RGB
    BC6H_SF,    // BPTC signed float RGB
    BC7,        // BPTC unorm RGBA
    BC7_SRGB,
    ETC2_RGB8,  // ES 3.2 Appendix C.1 (also ETC1)
    ETC2_SRGB8,
    ETC2_RGB8A1,  // punch-through alpha
    ETC2_SRGB8A1,
    ETC2_RGBA8,  // EAC alpha then ETC2 colour
    ETC2_SRGBA8,
    EAC_R11,
    EAC_R11_SNORM,
    EAC_RG11,
    EAC_RG11_SNORM,
    R8,   // red byte: (r, 0, 0, 1) (GL_R8, GL_RED)
    RG8,  // red, green bytes: (r, g, 0, 1) (GL_RG8, GL_RG)
    // 4 x signed normalized 16-bit: the accumulation buffer, as Mesa keeps it
    // (MESA_FORMAT_RGBA_SNORM16; values -1 .. 1).
    RGBA16_SNORM,
    Count,
};

struct FormatInfo {
    std::string_view name;
    uint8_t bytes;  // per texel; per block for a compressed format
    bool depth;
    bool stencil;
    bool is_float;
    uint8_t block = 1;  // texels on a side of a block: 4 for the compressed formats
    bool srgb = false;  // r, g, b stored sRGB-encoded (sampling converts them to linear)
    bool compressed() const { return block > 1; }
};

const FormatInfo& format_info(Format f);

// The bytes of one component of a vertex attribute of GL data type `type`
// (GL_FLOAT, GL_UNSIGNED_SHORT, ...), or 0 for a type a vertex attribute
// cannot have. The one table: the driver checks attributes by it and the
// functional GPU fetches them by it.
uint32_t gl_type_bytes(uint32_t type);
// The bytes one vertex's attribute of `size` components of `type` takes:
// size components, or one 32-bit word for the packed types
// (GL_INT_2_10_10_10_REV, GL_UNSIGNED_INT_2_10_10_10_REV).
bool gl_type_packed(uint32_t type);
inline uint32_t attribute_bytes(uint32_t type, uint32_t size) {
    return gl_type_packed(type) ? 4 : gl_type_bytes(type) * size;
}
inline uint32_t bytes_per_texel(Format f) {
    return format_info(f).bytes;
}
inline bool is_depth_format(Format f) {
    return f == Format::D16 || f == Format::D24X8 || f == Format::D24S8 || f == Format::D32F;
}
inline bool is_compressed(Format f) {
    return format_info(f).compressed();
}
// A surface's width or height in the units its memory is laid out in:
// texels, or blocks of a compressed format (rounded up).
inline uint32_t layout_units(Format f, uint32_t texels) {
    const uint32_t b = format_info(f).block;
    return (texels + b - 1) / b;
}

}  // namespace gpusim::gcs
