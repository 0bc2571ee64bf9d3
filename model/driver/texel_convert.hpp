#pragma once

// GL client pixel data (format, type, GL_UNPACK_ALIGNMENT) to the GPU's
// texel formats, and GL render-buffer formats to surface formats.

#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "gcs/formats.hpp"

namespace gpusim::driver {

// The GPU format a glTexImage2D(format, type) upload is stored in, or nullopt
// when the combination is not one the driver supports.
std::optional<gcs::Format> texture_format(uint32_t format, uint32_t type);

// Bytes one pixel takes in client memory, 0 for an unknown combination.
uint32_t client_pixel_bytes(uint32_t format, uint32_t type);

// The unpack pixel store (GL 4.6 §8.4.4.1, Table 8.1): how client images
// lie in memory. GL_UNPACK_LSB_FIRST concerns bitmaps only.
struct PixelUnpack {
    uint32_t alignment = 4, row_length = 0, skip_rows = 0, skip_pixels = 0;
    uint32_t image_height = 0, skip_images = 0;
    bool swap_bytes = false, lsb_first = false;
    // Whether rows follow each other as the alignment alone says.
    bool simple() const {
        return !row_length && !skip_rows && !skip_pixels && !image_height && !skip_images &&
               !swap_bytes;
    }
};

// The pixel transfer arithmetic (GL 2.1 §3.6.5, glPixelTransfer's scales
// and biases): a colour component c of an image being unpacked becomes
// c * scale + bias once converted to floating point (after luminance became
// RGB), a depth d becomes d * depth_scale + depth_bias.
struct PixelTransfer {
    std::array<float, 4> scale{1, 1, 1, 1}, bias{0, 0, 0, 0};
    float depth_scale = 1, depth_bias = 0;
    bool color_identity() const {
        return scale == std::array<float, 4>{1, 1, 1, 1} && bias == std::array<float, 4>{};
    }
    bool depth_identity() const { return depth_scale == 1 && depth_bias == 0; }
};

// The bytes GL_UNPACK_SWAP_BYTES reverses in a client pixel of (format,
// type): an element (a component, or a packed pixel's whole word); 1 for
// bytes; 0 for an unknown combination.
uint32_t client_swap_bytes(uint32_t format, uint32_t type);

// The width x height x depth image that the store `u` selects from `src`,
// packed tightly (alignment 1): GL 4.6 §8.4.4.1's row length, skipped
// pixels, rows and images, row alignment and byte swapping, for pixels of
// `pixel` bytes whose elements are `swap` bytes. nullopt when `src` is too
// short; `need` is then the bytes it needed.
std::optional<std::vector<uint8_t>> select_client_image(uint32_t pixel, uint32_t swap,
                                                        uint32_t width, uint32_t height,
                                                        uint32_t depth, const PixelUnpack& u,
                                                        std::span<const uint8_t> src,
                                                        uint64_t& need);

// A width x height bitmap (GL_BITMAP data: glBitmap, glPolygonStipple) as
// 0 or 1 per pixel, rows in GL order: GL 2.1 §3.6.4's unpacking of bits,
// rows of ceil(l / 8a) a bytes (l the row length or the width, a the
// alignment), skipped pixels counted in bits, each byte's bits from the
// most significant unless GL_UNPACK_LSB_FIRST. nullopt when `src` is too
// short; `need` is then the bytes it needed.
std::optional<std::vector<uint8_t>> unpack_bitmap(uint32_t width, uint32_t height,
                                                  const PixelUnpack& u,
                                                  std::span<const uint8_t> src, uint64_t& need);

// Bytes a width x height image takes in client memory with this alignment.
uint64_t client_image_bytes(uint32_t format, uint32_t type, uint32_t width, uint32_t height,
                            uint32_t unpack_alignment);

// Converts a client image to tightly packed texels of `to`, rows in GL order
// (row 0 is the bottom of the image). `src` must hold client_image_bytes().
std::vector<uint8_t> convert_image(uint32_t format, uint32_t type, gcs::Format to, uint32_t width,
                                   uint32_t height, uint32_t unpack_alignment,
                                   std::span<const uint8_t> src);

// --- Internal formats and the general unpack (GL 4.6 §8.4.4, §8.5) ---------

// The base internal formats of GL 4.6 Table 8.11 (with the compatibility
// profile's luminance and intensity).
enum class BaseFormat : uint8_t {
    None,
    Alpha,
    Luminance,
    LuminanceAlpha,
    Intensity,
    Red,
    Rg,
    Rgb,
    Rgba
};

// How a level of an internal format is stored: the GPU format, the base
// format whose components it holds, and the precision the values are
// rounded to first where the GPU would store fewer bits than the format
// the model has (Mesa's choice for llvmpipe: GL_RGB4 in 4 bits, GL_RGB10_A2's
// alpha in 2). 16-bit normalized and 8- and 16-bit signed normalized
// formats are kept in half floats, which hold their values to within a
// 2048th.
struct TexelStorage {
    gcs::Format format = gcs::Format::None;
    BaseFormat base = BaseFormat::None;
    enum Kind : uint8_t { Unorm, Snorm, Float, Rgb9e5 } kind = Unorm;
    std::array<uint8_t, 4> bits{};  // r, g, b, a after the base's selection; 0: kept as it is
    bool sized = false;             // a sized internal format (else the format and type choose)
    // Mesa keeps it in a packed format (B2G3R3, B4G4R4A4, R10G10B10A2 ...),
    // which it fills through 8-bit values (or floats, past 8 bits a field)
    // rather than converting each component straight to its precision.
    bool packed = false;
};

// GL 4.6 Table 8.11: the components of an RGBA colour that base format `b`
// takes, where a texture of it reads them (luminance and intensity in R, G
// and B, the others `zero`, a missing alpha `one`). Uploads select them from
// client pixels, and the border colour is "interpreted as an RGBA color to
// match the texture's internal format in a manner consistent with table
// 8.11" (§8.14.2).
template <typename T>
std::array<T, 4> base_components(BaseFormat b, const std::array<T, 4>& c, T zero, T one) {
    switch (b) {
        case BaseFormat::Alpha:
            return {zero, zero, zero, c[3]};
        case BaseFormat::Luminance:
            return {c[0], c[0], c[0], one};
        case BaseFormat::LuminanceAlpha:
            return {c[0], c[0], c[0], c[3]};
        case BaseFormat::Intensity:
            return {c[0], c[0], c[0], c[0]};
        case BaseFormat::Red:
            return {c[0], zero, zero, one};
        case BaseFormat::Rg:
            return {c[0], c[1], zero, one};
        case BaseFormat::Rgb:
            return {c[0], c[1], c[2], one};
        case BaseFormat::Rgba:
        case BaseFormat::None:
            break;
    }
    return c;
}

// A colour internal format's storage, or nullopt for one the driver does not know.
std::optional<TexelStorage> internal_storage(uint32_t internalformat);
// The storage a level of `f` implies when its internal format chose nothing.
TexelStorage format_storage(gcs::Format f);
// Whether client data of (format, type) can be unpacked (GL 4.6 Tables 8.3, 8.5).
bool client_format_known(uint32_t format, uint32_t type);
// Unpacks client pixels to floating-point RGBA (GL 4.6 §8.4.4.2: normalized
// fixed-point to [0, 1] or [-1, 1]), selects the storage's base components
// (Table 8.11), clamps and rounds them, and encodes them in its format;
// rows in GL order, like convert_image.
// With `transfer`, its scales and biases apply before the base components
// are taken.
std::vector<uint8_t> unpack_image(uint32_t format, uint32_t type, const TexelStorage& to,
                                  uint32_t width, uint32_t height, uint32_t unpack_alignment,
                                  std::span<const uint8_t> src,
                                  const PixelTransfer* transfer = nullptr);
// The texture swizzle (0-3 r..a, 4 zero, 5 one) that shows a storage's base
// format: the components of a wider GPU format it does not have read as 0
// (colour) or 1 (alpha), whatever a render into the level wrote there.
std::array<uint8_t, 4> base_swizzle(const TexelStorage& s);

// glRenderbufferStorage's internal format to a surface format.
// `desktop`: also the base internal formats (GL_RGBA, GL_DEPTH_COMPONENT, ...).
std::optional<gcs::Format> renderbuffer_format(uint32_t internalformat, bool desktop = false);

// A compressed internal format (S3TC, RGTC, BPTC, ETC2 / EAC, ETC1) to the
// block format the GPU stores it in, or nullopt for any other.
std::optional<gcs::Format> compressed_format(uint32_t internalformat);

// Bytes a width x height image of a compressed format takes: its blocks,
// whole ones at the right and top edges.
uint64_t compressed_image_bytes(gcs::Format f, uint64_t width, uint64_t height);

}  // namespace gpusim::driver
