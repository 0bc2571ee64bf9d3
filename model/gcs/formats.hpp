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
    Count,
};

struct FormatInfo {
    std::string_view name;
    uint8_t bytes;  // per texel
    bool depth;
    bool stencil;
    bool is_float;
};

const FormatInfo& format_info(Format f);

// The bytes of one component of a vertex attribute of GL data type `type`
// (GL_FLOAT, GL_UNSIGNED_SHORT, ...), or 0 for a type a vertex attribute
// cannot have. The one table: the driver checks attributes by it and the
// functional GPU fetches them by it.
uint32_t gl_type_bytes(uint32_t type);
inline uint32_t bytes_per_texel(Format f) {
    return format_info(f).bytes;
}

}  // namespace gpusim::gcs
