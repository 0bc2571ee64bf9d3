#include "driver/texel_convert.hpp"

#include <GLES2/gl2.h>
#include <GLES2/gl2ext.h>
#include <GLES3/gl32.h>

#include <cstring>

#include "common/error.hpp"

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

uint32_t client_pixel_bytes(uint32_t format, uint32_t type) {
    uint32_t comps = 0;
    switch (format) {
        case GL_RGBA:
        case GL_BGRA_EXT:
            comps = 4;
            break;
        case GL_RGB:
            comps = 3;
            break;
        case GL_LUMINANCE_ALPHA:
        case GL_RG:
            comps = 2;
            break;
        case GL_LUMINANCE:
        case GL_ALPHA:
        case GL_RED:
        case GL_DEPTH_COMPONENT:
        case GL_DEPTH_STENCIL:
            comps = 1;
            break;
        default:
            return 0;
    }
    switch (type) {
        case GL_UNSIGNED_BYTE:
            return comps;
        case GL_UNSIGNED_SHORT_5_6_5:
        case GL_UNSIGNED_SHORT_4_4_4_4:
        case GL_UNSIGNED_SHORT_5_5_5_1:
            return 2;
        case GL_UNSIGNED_SHORT:
            return 2 * comps;
        case GL_UNSIGNED_INT:
        case GL_UNSIGNED_INT_24_8:
            return 4 * comps;
        case GL_FLOAT:
            return 4 * comps;
        case GL_HALF_FLOAT:
        case GL_HALF_FLOAT_OES:
            return 2 * comps;
    }
    return 0;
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

}  // namespace gpusim::driver
