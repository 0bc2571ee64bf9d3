#include "driver/texel_convert.hpp"

#include <GLES2/gl2.h>
#include <GLES2/gl2ext.h>
#include <GLES3/gl32.h>

#include <algorithm>
#include <cmath>
#include <cstring>

#include "common/error.hpp"
#include "common/half.hpp"
#include "func/texel.hpp"

namespace gpusim::driver {

using gcs::Format;

std::optional<Format> texture_format(uint32_t format, uint32_t type) {
    switch (type) {
        case GL_UNSIGNED_BYTE:
            switch (format) {
                case GL_RGBA:
                    return Format::RGBA8;
                case GL_RGB:
                    return Format::RGBX8;
                case GL_BGRA_EXT:
                    return Format::RGBA8;
                case GL_LUMINANCE_ALPHA:
                    return Format::LA8;
                case GL_LUMINANCE:
                    return Format::L8;
                case GL_ALPHA:
                    return Format::A8;
                case GL_RED:
                    return Format::R8;
                case GL_RG:
                    return Format::RG8;
            }
            break;
        case GL_UNSIGNED_SHORT_5_6_5:
            if (format == GL_RGB) return Format::RGB565;
            break;
        case GL_UNSIGNED_SHORT_4_4_4_4:
            if (format == GL_RGBA) return Format::RGBA4;
            break;
        case GL_UNSIGNED_SHORT_5_5_5_1:
            if (format == GL_RGBA) return Format::RGB5A1;
            break;
        case GL_UNSIGNED_SHORT:
            if (format == GL_DEPTH_COMPONENT) return Format::D16;
            break;
        case GL_UNSIGNED_INT:
            if (format == GL_DEPTH_COMPONENT) return Format::D24X8;
            break;
        case GL_UNSIGNED_INT_24_8:
            if (format == GL_DEPTH_STENCIL) return Format::D24S8;
            break;
        case GL_FLOAT:
            if (format == GL_RGBA || format == GL_RGB) return Format::RGBA32F;
            if (format == GL_DEPTH_COMPONENT) return Format::D32F;
            break;
        case GL_HALF_FLOAT:
        case GL_HALF_FLOAT_OES:
            if (format == GL_RGBA || format == GL_RGB) return Format::RGBA16F;
            break;
    }
    return std::nullopt;
}

namespace {

// Desktop enums the ES headers lack.
constexpr uint32_t kGreen = 0x1904, kBlue = 0x1905, kBgr = 0x80E0, kAbgr = 0x8000;
constexpr uint32_t kUByte332 = 0x8032, kUByte233Rev = 0x8362, kUShort565Rev = 0x8364,
                   kUShort4444Rev = 0x8365, kUShort1555Rev = 0x8366, kUInt8888 = 0x8035,
                   kUInt8888Rev = 0x8367, kUInt1010102 = 0x8036, kUInt2101010Rev = 0x8368,
                   kUInt10f11f11fRev = 0x8C3B, kUInt5999Rev = 0x8C3E;

// The elements of a client pixel of `format` (GL 4.6 Table 8.3), as RGBA
// indices (0-3; 4 for luminance, which becomes R, G and B), or 0 of them.
uint32_t client_elements(uint32_t format, std::array<uint8_t, 4>& out) {
    auto set = [&](std::initializer_list<uint8_t> e) {
        std::copy(e.begin(), e.end(), out.begin());
        return uint32_t(e.size());
    };
    switch (format) {
        case GL_RED:
            return set({0});
        case kGreen:
            return set({1});
        case kBlue:
            return set({2});
        case GL_ALPHA:
            return set({3});
        case GL_RG:
            return set({0, 1});
        case GL_RGB:
            return set({0, 1, 2});
        case kBgr:
            return set({2, 1, 0});
        case GL_RGBA:
            return set({0, 1, 2, 3});
        case GL_BGRA_EXT:
            return set({2, 1, 0, 3});
        case kAbgr:
            return set({3, 2, 1, 0});
        case GL_LUMINANCE:
            return set({4});
        case GL_LUMINANCE_ALPHA:
            return set({4, 3});
    }
    return 0;
}

// A packed type's bitfields, from the first element's (GL 4.6 Table 8.6):
// widths and whether the first is in the low bits (the _REV types).
struct Packed {
    uint32_t bytes = 0;
    std::array<uint8_t, 4> width{};
    uint32_t fields = 0;
    bool reversed = false;
};
std::optional<Packed> packed_type(uint32_t type) {
    switch (type) {
        case kUByte332:
            return Packed{1, {3, 3, 2}, 3, false};
        case kUByte233Rev:
            return Packed{1, {3, 3, 2}, 3, true};
        case GL_UNSIGNED_SHORT_5_6_5:
            return Packed{2, {5, 6, 5}, 3, false};
        case kUShort565Rev:
            return Packed{2, {5, 6, 5}, 3, true};
        case GL_UNSIGNED_SHORT_4_4_4_4:
            return Packed{2, {4, 4, 4, 4}, 4, false};
        case kUShort4444Rev:
            return Packed{2, {4, 4, 4, 4}, 4, true};
        case GL_UNSIGNED_SHORT_5_5_5_1:
            return Packed{2, {5, 5, 5, 1}, 4, false};
        case kUShort1555Rev:
            return Packed{2, {5, 5, 5, 1}, 4, true};
        case kUInt8888:
            return Packed{4, {8, 8, 8, 8}, 4, false};
        case kUInt8888Rev:
            return Packed{4, {8, 8, 8, 8}, 4, true};
        case kUInt1010102:
            return Packed{4, {10, 10, 10, 2}, 4, false};
        case kUInt2101010Rev:
            return Packed{4, {10, 10, 10, 2}, 4, true};
    }
    return std::nullopt;
}

// Bytes of one element of a non-packed type, 0 if none.
uint32_t element_bytes(uint32_t type) {
    switch (type) {
        case GL_UNSIGNED_BYTE:
        case GL_BYTE:
            return 1;
        case GL_UNSIGNED_SHORT:
        case GL_SHORT:
        case GL_HALF_FLOAT:
        case GL_HALF_FLOAT_OES:
            return 2;
        case GL_UNSIGNED_INT:
        case GL_INT:
        case GL_FLOAT:
            return 4;
    }
    return 0;
}

}  // namespace

uint32_t client_pixel_bytes(uint32_t format, uint32_t type) {
    // Depth and stencil groups (GL 4.6 Table 8.5: DEPTH_STENCIL is one of
    // its two packed types).
    if (format == GL_DEPTH_STENCIL)
        return type == GL_UNSIGNED_INT_24_8 ? 4 : type == GL_FLOAT_32_UNSIGNED_INT_24_8_REV ? 8 : 0;
    if (type == GL_UNSIGNED_INT_24_8 || type == GL_FLOAT_32_UNSIGNED_INT_24_8_REV) return 0;
    if (format == GL_DEPTH_COMPONENT || format == GL_STENCIL_INDEX) return element_bytes(type);
    std::array<uint8_t, 4> e{};
    const uint32_t comps = client_elements(format, e);
    if (!comps) return 0;
    if (type == kUInt10f11f11fRev || type == kUInt5999Rev) return comps == 3 ? 4 : 0;
    if (auto p = packed_type(type)) return p->fields == comps ? p->bytes : 0;
    return element_bytes(type) * comps;
}

uint32_t client_swap_bytes(uint32_t format, uint32_t type) {
    // GL 4.6 §8.4.4.1: "If UNPACK_SWAP_BYTES is enabled, byte swapping of
    // each element is done"; a packed type's pixel is one element.
    if (type == kUInt10f11f11fRev || type == kUInt5999Rev || type == GL_UNSIGNED_INT_24_8) return 4;
    if (type == GL_FLOAT_32_UNSIGNED_INT_24_8_REV) return 4;  // two 32-bit elements
    if (auto p = packed_type(type)) return p->bytes;
    if (format == GL_DEPTH_COMPONENT || format == GL_DEPTH_STENCIL || format == GL_STENCIL_INDEX)
        return element_bytes(type);
    return client_pixel_bytes(format, type) ? element_bytes(type) : 0;
}

std::optional<std::vector<uint8_t>> select_client_image(uint32_t pixel, uint32_t swap,
                                                        uint32_t width, uint32_t height,
                                                        uint32_t depth, const PixelUnpack& u,
                                                        std::span<const uint8_t> src,
                                                        uint64_t& need) {
    // §8.4.4.1: a row holds row_length pixels (width when 0), padded to a
    // multiple of the alignment; an image holds image_height rows (height
    // when 0); the first pixel is skip_pixels into the row skip_rows into
    // the image skip_images in.
    const uint64_t l = u.row_length ? u.row_length : width;
    const uint64_t row = l * pixel;
    const uint64_t a = std::max<uint32_t>(u.alignment, 1);
    const uint64_t stride = (row + a - 1) / a * a;
    const uint64_t image = stride * (u.image_height ? u.image_height : height);
    const uint64_t first =
        u.skip_images * image + u.skip_rows * stride + uint64_t(u.skip_pixels) * pixel;
    need = width && height && depth
               ? first + (depth - 1) * image + (height - 1) * stride + uint64_t(width) * pixel
               : 0;
    if (src.size() < need) return std::nullopt;
    const uint64_t out_row = uint64_t(width) * pixel;
    std::vector<uint8_t> out(out_row * height * depth);
    for (uint32_t z = 0; z < depth; ++z)
        for (uint32_t y = 0; y < height; ++y)
            std::memcpy(out.data() + (uint64_t(z) * height + y) * out_row,
                        src.data() + first + z * image + y * stride, out_row);
    if (u.swap_bytes && swap > 1)
        for (size_t i = 0; i + swap <= out.size(); i += swap)
            std::reverse(out.begin() + int64_t(i), out.begin() + int64_t(i + swap));
    return out;
}

std::optional<std::vector<uint8_t>> unpack_bitmap(uint32_t width, uint32_t height,
                                                  const PixelUnpack& u,
                                                  std::span<const uint8_t> src, uint64_t& need) {
    const uint64_t l = u.row_length ? u.row_length : width;
    const uint64_t a = std::max<uint32_t>(u.alignment, 1);
    const uint64_t stride = (l + 8 * a - 1) / (8 * a) * a;
    need = width && height ? (u.skip_rows + uint64_t(height) - 1) * stride +
                                 (u.skip_pixels + uint64_t(width) - 1) / 8 + 1
                           : 0;
    if (src.size() < need) return std::nullopt;
    std::vector<uint8_t> out(uint64_t(width) * height);
    for (uint32_t j = 0; j < height; ++j)
        for (uint32_t i = 0; i < width; ++i) {
            const uint64_t bit = uint64_t(u.skip_pixels) + i;
            const uint8_t byte = src[(u.skip_rows + uint64_t(j)) * stride + bit / 8];
            const uint32_t shift = u.lsb_first ? bit % 8 : 7 - bit % 8;
            out[uint64_t(j) * width + i] = (byte >> shift) & 1;
        }
    return out;
}

uint64_t client_image_bytes(uint32_t format, uint32_t type, uint32_t width, uint32_t height,
                            uint32_t alignment) {
    const uint64_t row = uint64_t(client_pixel_bytes(format, type)) * width;
    const uint64_t stride = (row + alignment - 1) / alignment * alignment;
    return height == 0 ? 0 : stride * (height - 1) + row;
}

std::vector<uint8_t> convert_image(uint32_t format, uint32_t type, Format to, uint32_t width,
                                   uint32_t height, uint32_t alignment,
                                   std::span<const uint8_t> src) {
    const uint32_t in_bpp = client_pixel_bytes(format, type);
    const uint32_t out_bpp = gcs::bytes_per_texel(to);
    const uint64_t row = uint64_t(in_bpp) * width;
    const uint64_t stride = (row + alignment - 1) / alignment * alignment;
    if (src.size() < client_image_bytes(format, type, width, height, alignment))
        fail("image data of {} bytes is too small for {}x{} texels", src.size(), width, height);
    std::vector<uint8_t> out(uint64_t(width) * height * out_bpp);
    for (uint32_t y = 0; y < height; ++y) {
        const uint8_t* s = src.data() + stride * y;
        uint8_t* d = out.data() + uint64_t(width) * out_bpp * y;
        if (format == GL_RGB && type == GL_UNSIGNED_BYTE) {
            for (uint32_t x = 0; x < width; ++x) {
                d[4 * x + 0] = s[3 * x + 0];
                d[4 * x + 1] = s[3 * x + 1];
                d[4 * x + 2] = s[3 * x + 2];
                d[4 * x + 3] = 0xff;
            }
        } else if (format == GL_BGRA_EXT) {
            for (uint32_t x = 0; x < width; ++x) {
                d[4 * x + 0] = s[4 * x + 2];
                d[4 * x + 1] = s[4 * x + 1];
                d[4 * x + 2] = s[4 * x + 0];
                d[4 * x + 3] = s[4 * x + 3];
            }
        } else if (format == GL_DEPTH_COMPONENT && type == GL_UNSIGNED_INT) {
            for (uint32_t x = 0; x < width; ++x) {
                uint32_t v;
                std::memcpy(&v, s + 4 * x, 4);
                v >>= 8;
                std::memcpy(d + 4 * x, &v, 4);
            }
        } else if (type == GL_UNSIGNED_INT_24_8) {
            for (uint32_t x = 0; x < width; ++x) {
                uint32_t v;
                std::memcpy(&v, s + 4 * x, 4);
                v = (v >> 8) | ((v & 0xff) << 24);
                std::memcpy(d + 4 * x, &v, 4);
            }
        } else if ((type == GL_FLOAT || type == GL_HALF_FLOAT || type == GL_HALF_FLOAT_OES) &&
                   format == GL_RGB) {
            const uint32_t c = type == GL_FLOAT ? 4 : 2;
            for (uint32_t x = 0; x < width; ++x) {
                std::memcpy(d + 4 * c * x, s + 3 * c * x, 3 * c);
                if (c == 4) {
                    const float one = 1.0f;
                    std::memcpy(d + 16 * x + 12, &one, 4);
                } else {
                    const uint16_t one = 0x3c00;
                    std::memcpy(d + 8 * x + 6, &one, 2);
                }
            }
        } else {
            if (in_bpp != out_bpp)
                fail("internal error: no conversion from GL format 0x{:x}/0x{:x}", format, type);
            std::memcpy(d, s, row);
        }
    }
    return out;
}

std::optional<Format> compressed_format(uint32_t f) {
    switch (f) {
        case 0x83F0:  // GL_COMPRESSED_RGB_S3TC_DXT1_EXT
            return Format::BC1;
        case 0x83F1:  // GL_COMPRESSED_RGBA_S3TC_DXT1_EXT
            return Format::BC1A;
        case 0x83F2:  // GL_COMPRESSED_RGBA_S3TC_DXT3_EXT
            return Format::BC2;
        case 0x83F3:  // GL_COMPRESSED_RGBA_S3TC_DXT5_EXT
            return Format::BC3;
        case 0x8C4C:  // GL_COMPRESSED_SRGB_S3TC_DXT1_EXT
            return Format::BC1_SRGB;
        case 0x8C4D:  // GL_COMPRESSED_SRGB_ALPHA_S3TC_DXT1_EXT
            return Format::BC1A_SRGB;
        case 0x8C4E:  // GL_COMPRESSED_SRGB_ALPHA_S3TC_DXT3_EXT
            return Format::BC2_SRGB;
        case 0x8C4F:  // GL_COMPRESSED_SRGB_ALPHA_S3TC_DXT5_EXT
            return Format::BC3_SRGB;
        case 0x8DBB:  // GL_COMPRESSED_RED_RGTC1
            return Format::BC4;
        case 0x8DBC:  // GL_COMPRESSED_SIGNED_RED_RGTC1
            return Format::BC4_SNORM;
        case 0x8DBD:  // GL_COMPRESSED_RG_RGTC2
            return Format::BC5;
        case 0x8DBE:  // GL_COMPRESSED_SIGNED_RG_RGTC2
            return Format::BC5_SNORM;
        case 0x8E8C:  // GL_COMPRESSED_RGBA_BPTC_UNORM
            return Format::BC7;
        case 0x8E8D:  // GL_COMPRESSED_SRGB_ALPHA_BPTC_UNORM
            return Format::BC7_SRGB;
        case 0x8E8E:  // GL_COMPRESSED_RGB_BPTC_SIGNED_FLOAT
            return Format::BC6H_SF;
        case 0x8E8F:  // GL_COMPRESSED_RGB_BPTC_UNSIGNED_FLOAT
            return Format::BC6H_UF;
        case 0x8D64:  // GL_ETC1_RGB8_OES: ETC2 decodes ETC1 blocks as ETC1 does
        case 0x9274:  // GL_COMPRESSED_RGB8_ETC2
            return Format::ETC2_RGB8;
        case 0x9275:  // GL_COMPRESSED_SRGB8_ETC2
            return Format::ETC2_SRGB8;
        case 0x9276:  // GL_COMPRESSED_RGB8_PUNCHTHROUGH_ALPHA1_ETC2
            return Format::ETC2_RGB8A1;
        case 0x9277:  // GL_COMPRESSED_SRGB8_PUNCHTHROUGH_ALPHA1_ETC2
            return Format::ETC2_SRGB8A1;
        case 0x9278:  // GL_COMPRESSED_RGBA8_ETC2_EAC
            return Format::ETC2_RGBA8;
        case 0x9279:  // GL_COMPRESSED_SRGB8_ALPHA8_ETC2_EAC
            return Format::ETC2_SRGBA8;
        case 0x9270:  // GL_COMPRESSED_R11_EAC
            return Format::EAC_R11;
        case 0x9271:  // GL_COMPRESSED_SIGNED_R11_EAC
            return Format::EAC_R11_SNORM;
        case 0x9272:  // GL_COMPRESSED_RG11_EAC
            return Format::EAC_RG11;
        case 0x9273:  // GL_COMPRESSED_SIGNED_RG11_EAC
            return Format::EAC_RG11_SNORM;
    }
    return std::nullopt;
}

uint64_t compressed_image_bytes(Format f, uint64_t width, uint64_t height) {
    const auto& info = gcs::format_info(f);
    return ((width + info.block - 1) / info.block) * ((height + info.block - 1) / info.block) *
           info.bytes;
}

std::optional<Format> renderbuffer_format(uint32_t f, bool desktop) {
    switch (f) {
        case GL_RGBA4:
            return Format::RGBA4;
        case GL_RGB5_A1:
            return Format::RGB5A1;
        case GL_RGB565:
            return Format::RGB565;
        case GL_RGBA8:
            return Format::RGBA8;
        case GL_RGB8:
            return Format::RGBX8;
        case GL_DEPTH_COMPONENT16:
            return Format::D16;
        case GL_DEPTH_COMPONENT24:
            return Format::D24X8;
        case GL_DEPTH_COMPONENT32F:
            return Format::D32F;
        case GL_DEPTH24_STENCIL8:
            return Format::D24S8;
        case GL_STENCIL_INDEX8:
            return Format::S8;
        case GL_RGBA16F:
            return Format::RGBA16F;
        case GL_RGBA32F:
            return Format::RGBA32F;
        case GL_R11F_G11F_B10F:
            return Format::R11G11B10F;
        case GL_SRGB8_ALPHA8:
            return Format::SRGBA8;
        case GL_R8:
            return Format::R8;
        case GL_RG8:
            return Format::RG8;
    }
    // Desktop GL takes the base internal formats too (GL 4.6 §9.2.4 with
    // Table 8.11), as the sized formats Mesa chooses for them.
    if (!desktop) return std::nullopt;
    switch (f) {
        case GL_RGBA:
            return Format::RGBA8;
        case GL_RGB:
            return Format::RGBX8;
        case GL_RED:
            return Format::R8;
        case GL_RG:
            return Format::RG8;
        case GL_DEPTH_COMPONENT:
            return Format::D24X8;
        case GL_DEPTH_STENCIL:
            return Format::D24S8;
        case 0x1901:  // GL_STENCIL_INDEX
            return Format::S8;
    }
    return std::nullopt;
}

// --- Internal formats and the general unpack ----------------------------------

std::optional<TexelStorage> internal_storage(uint32_t f) {
    using B = BaseFormat;
    using K = TexelStorage::Kind;
    auto st = [](Format fmt, B base, K kind, std::array<uint8_t, 4> bits, bool sized = true) {
        return TexelStorage{fmt, base, kind, bits, sized, false};
    };
    auto packed = [](TexelStorage t) {
        t.packed = true;
        return t;
    };
    constexpr std::array<uint8_t, 4> k8{8, 8, 8, 8}, k16{16, 16, 16, 16}, kNone{};
    switch (f) {
        // Unsized: the format and type choose where they can (GL ES 3.2 Table 8.2).
        case GL_ALPHA:
            return st(Format::A8, B::Alpha, K::Unorm, k8, false);
        case 1:
        case GL_LUMINANCE:
            return st(Format::L8, B::Luminance, K::Unorm, k8, false);
        case 2:
        case GL_LUMINANCE_ALPHA:
            return st(Format::LA8, B::LuminanceAlpha, K::Unorm, k8, false);
        case GL_RED:
            return st(Format::R8, B::Red, K::Unorm, k8, false);
        case GL_RG:
            return st(Format::RG8, B::Rg, K::Unorm, k8, false);
        case 3:
        case GL_RGB:
            return st(Format::RGBX8, B::Rgb, K::Unorm, k8, false);
        case 4:
        case GL_RGBA:
            return st(Format::RGBA8, B::Rgba, K::Unorm, k8, false);
        // Alpha, luminance and intensity (compatibility profile).
        case 0x803B:  // GL_ALPHA4 (Mesa: A8)
        case 0x803C:  // GL_ALPHA8
        case 0x803D:  // GL_ALPHA12
        case 0x803E:  // GL_ALPHA16
            return st(Format::A8, B::Alpha, K::Unorm, k8);
        case 0x803F:  // GL_LUMINANCE4 (Mesa: L8)
        case 0x8040:  // GL_LUMINANCE8
        case 0x8041:  // GL_LUMINANCE12
        case 0x8042:  // GL_LUMINANCE16
            return st(Format::L8, B::Luminance, K::Unorm, k8);
        case 0x8043:  // GL_LUMINANCE4_ALPHA4 (Mesa: L4A4)
            return packed(st(Format::LA8, B::LuminanceAlpha, K::Unorm, {4, 4, 4, 4}));
        case 0x8044:  // GL_LUMINANCE6_ALPHA2 (Mesa: L8A8)
        case 0x8045:  // GL_LUMINANCE8_ALPHA8
        case 0x8046:  // GL_LUMINANCE12_ALPHA4
        case 0x8047:  // GL_LUMINANCE12_ALPHA12
        case 0x8048:  // GL_LUMINANCE16_ALPHA16
            return st(Format::LA8, B::LuminanceAlpha, K::Unorm, k8);
        case 0x8049:  // GL_INTENSITY
        case 0x804A:  // GL_INTENSITY4
        case 0x804B:  // GL_INTENSITY8
        case 0x804C:  // GL_INTENSITY12
        case 0x804D:  // GL_INTENSITY16
            return st(Format::RGBA8, B::Intensity, K::Unorm, k8);
        // Red and red-green.
        case GL_R8:
            return st(Format::R8, B::Red, K::Unorm, k8);
        case 0x822A:  // GL_R16
            return st(Format::RGBA16F, B::Red, K::Unorm, k16);
        case GL_R8_SNORM:
            return st(Format::RGBA16F, B::Red, K::Snorm, k8);
        case 0x8F98:  // GL_R16_SNORM
            return st(Format::RGBA16F, B::Red, K::Snorm, k16);
        case GL_R16F:
            return st(Format::RGBA16F, B::Red, K::Float, kNone);
        case GL_R32F:
            return st(Format::RGBA32F, B::Red, K::Float, kNone);
        case GL_RG8:
            return st(Format::RG8, B::Rg, K::Unorm, k8);
        case 0x822C:  // GL_RG16
            return st(Format::RGBA16F, B::Rg, K::Unorm, k16);
        case GL_RG8_SNORM:
            return st(Format::RGBA16F, B::Rg, K::Snorm, k8);
        case 0x8F99:  // GL_RG16_SNORM
            return st(Format::RGBA16F, B::Rg, K::Snorm, k16);
        case GL_RG16F:
            return st(Format::RGBA16F, B::Rg, K::Float, kNone);
        case GL_RG32F:
            return st(Format::RGBA32F, B::Rg, K::Float, kNone);
        // RGB.
        case GL_RGB8:
            return st(Format::RGBX8, B::Rgb, K::Unorm, k8);
        case 0x8052:  // GL_RGB10 (Mesa: R10G10B10X2; stored in 8 bits here)
            return packed(st(Format::RGBX8, B::Rgb, K::Unorm, {10, 10, 10, 2}));
        case 0x2A10:  // GL_R3_G3_B2 (Mesa: B2G3R3)
            return packed(st(Format::RGBX8, B::Rgb, K::Unorm, {3, 3, 2, 8}));
        case 0x804F:  // GL_RGB4 (Mesa: B4G4R4X4)
            return packed(st(Format::RGBA4, B::Rgb, K::Unorm, {4, 4, 4, 4}));
        case 0x8050:  // GL_RGB5 (Mesa: B5G5R5X1)
            return packed(st(Format::RGB5A1, B::Rgb, K::Unorm, {5, 5, 5, 1}));
        case GL_RGB565:
            return packed(st(Format::RGB565, B::Rgb, K::Unorm, {5, 6, 5, 8}));
        case 0x8053:  // GL_RGB12 (Mesa: R16G16B16X16)
        case 0x8054:  // GL_RGB16
            return st(Format::RGBA16F, B::Rgb, K::Unorm, k16);
        case GL_RGB8_SNORM:
            return st(Format::RGBA16F, B::Rgb, K::Snorm, k8);
        case 0x8F9A:  // GL_RGB16_SNORM
            return st(Format::RGBA16F, B::Rgb, K::Snorm, k16);
        case GL_RGB16F:
            return st(Format::RGBA16F, B::Rgb, K::Float, kNone);
        case GL_RGB32F:
            return st(Format::RGBA32F, B::Rgb, K::Float, kNone);
        case GL_R11F_G11F_B10F:
            return st(Format::R11G11B10F, B::Rgb, K::Float, kNone);
        case GL_RGB9_E5:
            return st(Format::RGBA16F, B::Rgb, K::Rgb9e5, kNone);
        case 0x8C40:  // GL_SRGB
        case GL_SRGB8:
            return st(Format::SRGBA8, B::Rgb, K::Unorm, k8);
        // RGBA.
        case GL_RGBA8:
            return st(Format::RGBA8, B::Rgba, K::Unorm, k8);
        case 0x8055:  // GL_RGBA2 (Mesa: B4G4R4A4)
        case GL_RGBA4:
            return packed(st(Format::RGBA4, B::Rgba, K::Unorm, {4, 4, 4, 4}));
        case GL_RGB5_A1:
            return packed(st(Format::RGB5A1, B::Rgba, K::Unorm, {5, 5, 5, 1}));
        case GL_RGB10_A2:  // stored in 8 bits here, its 2-bit alpha kept
            return packed(st(Format::RGBA8, B::Rgba, K::Unorm, {10, 10, 10, 2}));
        case 0x805A:  // GL_RGBA12 (Mesa: R16G16B16A16)
        case 0x805B:  // GL_RGBA16
            return st(Format::RGBA16F, B::Rgba, K::Unorm, k16);
        case GL_RGBA8_SNORM:
            return st(Format::RGBA16F, B::Rgba, K::Snorm, k8);
        case 0x8F9B:  // GL_RGBA16_SNORM
            return st(Format::RGBA16F, B::Rgba, K::Snorm, k16);
        case GL_RGBA16F:
            return st(Format::RGBA16F, B::Rgba, K::Float, kNone);
        case GL_RGBA32F:
            return st(Format::RGBA32F, B::Rgba, K::Float, kNone);
        case 0x8C42:  // GL_SRGB_ALPHA
        case GL_SRGB8_ALPHA8:
            return st(Format::SRGBA8, B::Rgba, K::Unorm, k8);
        case 0x8C44:  // GL_SLUMINANCE_ALPHA
        case 0x8C45:  // GL_SLUMINANCE8_ALPHA8
            return st(Format::SRGBA8, B::LuminanceAlpha, K::Unorm, k8);
        case 0x8C46:  // GL_SLUMINANCE
        case 0x8C47:  // GL_SLUMINANCE8
            return st(Format::SRGBA8, B::Luminance, K::Unorm, k8);
    }
    return std::nullopt;
}

TexelStorage format_storage(Format f) {
    using B = BaseFormat;
    const gcs::FormatInfo& info = gcs::format_info(f);
    TexelStorage s{
        f, B::Rgba, info.is_float ? TexelStorage::Float : TexelStorage::Unorm, {}, false};
    switch (f) {
        case Format::A8:
            s.base = B::Alpha;
            break;
        case Format::L8:
            s.base = B::Luminance;
            break;
        case Format::LA8:
            s.base = B::LuminanceAlpha;
            break;
        case Format::R8:
            s.base = B::Red;
            break;
        case Format::RG8:
            s.base = B::Rg;
            break;
        case Format::RGBX8:
        case Format::RGB565:
        case Format::R11G11B10F:
            s.base = B::Rgb;
            break;
        default:
            break;
    }
    return s;
}

bool client_format_known(uint32_t format, uint32_t type) {
    std::array<uint8_t, 4> e{};
    if (!client_elements(format, e) || client_pixel_bytes(format, type) == 0) return false;
    // GL 4.6 Table 8.8: a packed type of three fields is RGB data only, one
    // of four RGBA or BGRA (and EXT_abgr's ABGR, as Mesa accepts it).
    const bool three = type == kUInt10f11f11fRev || type == kUInt5999Rev ||
                       (packed_type(type) && packed_type(type)->fields == 3);
    if (three) return format == GL_RGB;
    if (packed_type(type)) return format == GL_RGBA || format == GL_BGRA_EXT || format == kAbgr;
    return true;
}

namespace {

// EXT_texture_shared_exponent: N = 9 mantissa bits, bias 15, and the
// values the encoding rounds a colour to.
func::RGBA round_rgb9e5(const func::RGBA& c) {
    constexpr int kN = 9, kB = 15, kEmax = 31;
    const float max_value = float((1 << kN) - 1) / float(1 << kN) * std::ldexp(1.0f, kEmax - kB);
    float v[3];
    for (int i = 0; i < 3; ++i) v[i] = std::clamp(std::isnan(c[i]) ? 0.0f : c[i], 0.0f, max_value);
    const float maxc = std::max({v[0], v[1], v[2]});
    int exp = std::max(-kB - 1, maxc > 0 ? int(std::floor(std::log2(maxc))) : -kB - 1) + 1 + kB;
    if (std::floor(maxc / std::ldexp(1.0f, exp - kB - kN) + 0.5f) == float(1 << kN)) ++exp;
    const float scale = std::ldexp(1.0f, exp - kB - kN);
    func::RGBA out = c;
    for (int i = 0; i < 3; ++i) out[i] = std::floor(v[i] / scale + 0.5f) * scale;
    return out;
}

// EXT_packed_float's unsigned 11- and 10-bit floats (5 exponent bits, bias
// 15, `mbits` mantissa bits), the mantissa truncated from the float's, and
// values too small for a normal number flushed to 0, as Mesa stores them;
// negative values and -inf are 0, larger ones the largest finite value.
uint32_t truncated_uf(float f, uint32_t mbits) {
    if (std::isnan(f)) return (31u << mbits) | 1u;
    if (!(f > 0.0f)) return 0;
    const float largest = std::ldexp(2.0f - std::ldexp(1.0f, -int(mbits)), 15);
    if (f > largest) return (30u << mbits) | ((1u << mbits) - 1);
    uint32_t bits;
    std::memcpy(&bits, &f, 4);
    const int exponent = int((bits >> 23) & 0xff) - 127;
    if (exponent <= -15) return 0;
    return uint32_t(exponent + 15) << mbits | ((bits & 0x7fffff) >> (23 - mbits));
}

func::RGBA decode_rgb9e5(uint32_t v) {
    const float scale = std::ldexp(1.0f, int(v >> 27) - 15 - 9);
    return {float(v & 0x1ff) * scale, float((v >> 9) & 0x1ff) * scale,
            float((v >> 18) & 0x1ff) * scale, 1.0f};
}

// One element of client data as it came: a w-bit unsigned or signed
// normalized integer, or a float.
struct Element {
    enum Kind : uint8_t { Unorm, Snorm, Float } kind = Unorm;
    uint8_t bits = 1;
    int64_t i = 0;
    float f = 0;
};
constexpr Element kZero{Element::Unorm, 1, 0, 0}, kOne{Element::Unorm, 1, 1, 0};

uint64_t max_unsigned(uint32_t bits) {
    return bits >= 64 ? ~uint64_t(0) : (uint64_t(1) << bits) - 1;
}

// Normalized integers between precisions, as llvmpipe's Mesa converts
// them (its format_utils.h) when it stores a texture: fewer bits by
// rounding (x * max_dst + half of the source's range) / max_src, more by
// repeating the bits, a signed one to fewer bits by an arithmetic shift.
uint64_t unorm_to_unorm(uint64_t x, uint32_t src, uint32_t dst) {
    if (src < dst)
        return x * (max_unsigned(dst) / max_unsigned(src)) +
               (dst % src ? x >> (src - dst % src) : 0);
    if (src > dst)
        return (x * max_unsigned(dst) + ((uint64_t(1) << (src - 1)) - 1)) / max_unsigned(src);
    return x;
}
int64_t snorm_to_snorm(int64_t x, uint32_t src, uint32_t dst) {
    const int64_t max_src = int64_t(max_unsigned(src - 1)),
                  max_dst = int64_t(max_unsigned(dst - 1));
    if (x < -max_src) return -max_dst;
    if (src < dst) {
        const int64_t m = int64_t(max_unsigned(dst - 1) / max_unsigned(src - 1));
        const uint32_t r = (dst - 1) % (src - 1);
        return x * m + (r ? x >> ((src - 1) - r) : 0);
    }
    return x >> (src - dst);
}
// GL 4.6 §2.3.5.1 and .2 (eq. 2.3, 2.4): a float to b bits, to nearest (even).
uint64_t float_to_unorm(float f, uint32_t b) {
    if (!(f > 0.0f)) return 0;
    if (f > 1.0f) return max_unsigned(b);
    return uint64_t(std::nearbyint(double(f) * double(max_unsigned(b))));
}
int64_t float_to_snorm(float f, uint32_t b) {
    const double m = double(max_unsigned(b - 1));
    if (std::isnan(f)) return 0;
    return int64_t(std::nearbyint(std::clamp(double(f), -1.0, 1.0) * m));
}

// GL 4.6 §8.4.4.2 (eq. 2.1 and 2.2): an element as a float.
float to_float(const Element& e) {
    switch (e.kind) {
        case Element::Unorm:
            return float(double(e.i) / double(max_unsigned(e.bits)));
        case Element::Snorm: {
            const double m = double(max_unsigned(e.bits - 1));
            return float(std::max(double(e.i) / m, -1.0));
        }
        case Element::Float:
            return e.f;
    }
    return 0.0f;
}
uint64_t to_unorm(const Element& e, uint32_t b) {
    switch (e.kind) {
        case Element::Unorm:
            return unorm_to_unorm(uint64_t(e.i), e.bits, b);
        case Element::Snorm:
            return e.i < 0 ? 0 : unorm_to_unorm(uint64_t(e.i), e.bits - 1u, b);
        case Element::Float:
            return float_to_unorm(e.f, b);
    }
    return 0;
}
int64_t to_snorm(const Element& e, uint32_t b) {
    switch (e.kind) {
        case Element::Unorm:
            return int64_t(unorm_to_unorm(uint64_t(e.i), e.bits, b - 1));
        case Element::Snorm:
            return snorm_to_snorm(e.i, e.bits, b);
        case Element::Float:
            return float_to_snorm(e.f, b);
    }
    return 0;
}

// One element of a non-packed type.
Element element(uint32_t type, const uint8_t* p) {
    auto load = [&](auto v) {
        std::memcpy(&v, p, sizeof v);
        return v;
    };
    switch (type) {
        case GL_UNSIGNED_BYTE:
            return {Element::Unorm, 8, p[0], 0};
        case GL_BYTE:
            return {Element::Snorm, 8, int8_t(p[0]), 0};
        case GL_UNSIGNED_SHORT:
            return {Element::Unorm, 16, load(uint16_t()), 0};
        case GL_SHORT:
            return {Element::Snorm, 16, load(int16_t()), 0};
        case GL_UNSIGNED_INT:
            return {Element::Unorm, 32, load(uint32_t()), 0};
        case GL_INT:
            return {Element::Snorm, 32, load(int32_t()), 0};
        case GL_FLOAT:
            return {Element::Float, 32, 0, load(float())};
        case GL_HALF_FLOAT:
        case GL_HALF_FLOAT_OES:
            return {Element::Float, 16, 0, half_to_float(load(uint16_t()))};
    }
    return kZero;
}

// What a client pixel of (format, type) holds, looked up once per image:
// its elements' RGBA indices and, for a packed type, its bitfields.
struct ClientLayout {
    std::array<uint8_t, 4> elements{};
    uint32_t count = 0;
    uint32_t type = 0;
    std::optional<Packed> packed;
    uint32_t element_bytes = 0;
    ClientLayout(uint32_t format, uint32_t t)
        : count(client_elements(format, elements)),
          type(t),
          packed(packed_type(t)),
          element_bytes(driver::element_bytes(t)) {}
};

// A client pixel as RGBA: its elements where the format puts them, the
// others 0 (colour) or 1 (alpha) (GL 4.6 §8.4.4.4, conversion to RGBA;
// luminance to R, G and B, compatibility profile §8.4.4.3).
std::array<Element, 4> client_pixel(const ClientLayout& l, const uint8_t* p) {
    std::array<Element, 4> raw{};
    auto floats = [&](const func::RGBA& c) {
        for (size_t i = 0; i < 3; ++i) raw[i] = {Element::Float, 32, 0, c[i]};
    };
    if (l.type == kUInt10f11f11fRev) {
        floats(func::decode(Format::R11G11B10F, p));
    } else if (l.type == kUInt5999Rev) {
        uint32_t v;
        std::memcpy(&v, p, 4);
        floats(decode_rgb9e5(v));
    } else if (const auto& pk = l.packed) {
        uint32_t v = 0;
        std::memcpy(&v, p, pk->bytes);
        // Non-reversed: the first element in the highest bits.
        uint32_t shift = pk->reversed ? 0 : pk->bytes * 8;
        for (uint32_t i = 0; i < pk->fields; ++i) {
            const uint32_t w = pk->width[i];
            if (!pk->reversed) shift -= w;
            raw[i] = {Element::Unorm, uint8_t(w), int64_t((v >> shift) & ((1u << w) - 1)), 0};
            if (pk->reversed) shift += w;
        }
    } else {
        for (uint32_t i = 0; i < l.count; ++i) raw[i] = element(l.type, p + i * l.element_bytes);
    }
    std::array<Element, 4> c{kZero, kZero, kZero, kOne};
    for (uint32_t i = 0; i < l.count; ++i) {
        if (l.elements[i] == 4)
            c[0] = c[1] = c[2] = raw[i];
        else
            c[l.elements[i]] = raw[i];
    }
    return c;
}

}  // namespace

std::vector<uint8_t> unpack_image(uint32_t format, uint32_t type, const TexelStorage& to,
                                  uint32_t width, uint32_t height, uint32_t alignment,
                                  std::span<const uint8_t> src, const PixelTransfer* transfer) {
    if (transfer && transfer->color_identity()) transfer = nullptr;
    const uint32_t in_bpp = client_pixel_bytes(format, type);
    if (!in_bpp || !client_format_known(format, type))
        fail("internal error: no unpack of GL format 0x{:x} with type 0x{:x}", format, type);
    const uint32_t out_bpp = gcs::bytes_per_texel(to.format);
    const uint64_t row = uint64_t(in_bpp) * width;
    const uint64_t stride = (row + alignment - 1) / alignment * alignment;
    if (src.size() < client_image_bytes(format, type, width, height, alignment))
        fail("image data of {} bytes is too small for {}x{} texels", src.size(), width, height);
    const ClientLayout layout(format, type);
    const uint32_t widest = *std::max_element(to.bits.begin(), to.bits.end());
    const bool rgba_floats = format == GL_RGBA && type == GL_FLOAT;
    std::vector<uint8_t> out(uint64_t(width) * height * out_bpp);
    for (uint32_t y = 0; y < height; ++y)
        for (uint32_t x = 0; x < width; ++x) {
            // Table 8.11: the components the base format takes, where the
            // storage's decode (and base_swizzle) expect them.
            std::array<Element, 4> c = client_pixel(layout, src.data() + stride * y + in_bpp * x);
            if (transfer)
                for (size_t i = 0; i < 4; ++i)
                    c[i] = {Element::Float, 32, 0,
                            to_float(c[i]) * transfer->scale[i] + transfer->bias[i]};
            const std::array<Element, 4> t = base_components(to.base, c, kZero, kOne);
            // §8.5: a fixed-point format's components are clamped to its
            // range and rounded to its precision. A packed format of at
            // most 8 bits a field takes the data through 8-bit values first
            // (but RGBA floats, which Mesa packs as they are), and a wider
            // one through floats, as llvmpipe's Mesa stores them.
            func::RGBA v{};
            for (size_t i = 0; i < 4; ++i) {
                const uint32_t b = to.bits[i];
                if (to.kind == TexelStorage::Unorm && b) {
                    uint64_t q;
                    if (!to.packed)
                        q = to_unorm(t[i], b);
                    else if (widest <= 8 && !rgba_floats)
                        q = unorm_to_unorm(to_unorm(t[i], 8), 8, b);
                    else
                        q = float_to_unorm(to_float(t[i]), b);
                    v[i] = float(double(q) / double(max_unsigned(b)));
                } else if (to.kind == TexelStorage::Snorm && b) {
                    v[i] = float(double(to_snorm(t[i], b)) / double(max_unsigned(b - 1)));
                } else {
                    v[i] = to_float(t[i]);
                    if (to.kind == TexelStorage::Unorm) v[i] = std::clamp(v[i], 0.0f, 1.0f);
                }
            }
            if (to.kind == TexelStorage::Rgb9e5) v = round_rgb9e5(v);
            uint8_t* texel = out.data() + (uint64_t(width) * y + x) * out_bpp;
            if (to.format == Format::R11G11B10F) {
                const uint32_t packed = truncated_uf(v[0], 6) | truncated_uf(v[1], 6) << 11 |
                                        truncated_uf(v[2], 5) << 22;
                std::memcpy(texel, &packed, 4);
            } else {
                func::encode(to.format, v, texel);
            }
        }
    return out;
}

std::array<uint8_t, 4> base_swizzle(const TexelStorage& s) {
    // What the GPU format shows by itself.
    const BaseFormat own = format_storage(s.format).base;
    if (own == s.base) return {0, 1, 2, 3};
    switch (s.base) {
        case BaseFormat::Alpha:
            return {4, 4, 4, 3};
        case BaseFormat::Luminance:
            return {0, 0, 0, 5};
        case BaseFormat::LuminanceAlpha:
            return {0, 0, 0, 3};
        case BaseFormat::Intensity:
            return {0, 0, 0, 0};
        case BaseFormat::Red:
            return {0, 4, 4, 5};
        case BaseFormat::Rg:
            return {0, 1, 4, 5};
        case BaseFormat::Rgb:
            return {0, 1, 2, 5};
        default:
            return {0, 1, 2, 3};
    }
}

}  // namespace gpusim::driver
