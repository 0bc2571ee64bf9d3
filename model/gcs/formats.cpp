#include "gcs/formats.hpp"

#include <GLES2/gl2.h>
#include <GLES2/gl2ext.h>
#include <GLES3/gl32.h>

namespace gpusim::gcs {

const FormatInfo& format_info(Format f) {
    static const FormatInfo table[] = {
        {"none", 0, false, false, false},
        {"RGBA8", 4, false, false, false},
        {"RGBX8", 4, false, false, false},
        {"BGRA8", 4, false, false, false},
        {"RGB565", 2, false, false, false},
        {"RGBA4", 2, false, false, false},
        {"RGB5A1", 2, false, false, false},
        {"LA8", 2, false, false, false},
        {"L8", 1, false, false, false},
        {"A8", 1, false, false, false},
        {"RGBA16F", 8, false, false, true},
        {"RGBA32F", 16, false, false, true},
        {"R11G11B10F", 4, false, false, true},
        {"D16", 2, true, false, false},
        {"D24X8", 4, true, false, false},
        {"D24S8", 4, true, true, false},
        {"D32F", 4, true, false, true},
        {"S8", 1, false, true, false},
        {"SRGBA8", 4, false, false, false, 1, true},
        {"BC1", 8, false, false, false, 4},
        {"BC1A", 8, false, false, false, 4},
        {"BC2", 16, false, false, false, 4},
        {"BC3", 16, false, false, false, 4},
        {"BC1_SRGB", 8, false, false, false, 4, true},
        {"BC1A_SRGB", 8, false, false, false, 4, true},
        {"BC2_SRGB", 16, false, false, false, 4, true},
        {"BC3_SRGB", 16, false, false, false, 4, true},
        {"BC4", 8, false, false, false, 4},
        {"BC4_SNORM", 8, false, false, false, 4},
        {"BC5", 16, false, false, false, 4},
        {"BC5_SNORM", 16, false, false, false, 4},
        {"BC6H_UF", 16, false, false, true, 4},
        {"BC6H_SF", 16, false, false, true, 4},
        {"BC7", 16, false, false, false, 4},
        {"BC7_SRGB", 16, false, false, false, 4, true},
        {"ETC2_RGB8", 8, false, false, false, 4},
        {"ETC2_SRGB8", 8, false, false, false, 4, true},
        {"ETC2_RGB8A1", 8, false, false, false, 4},
        {"ETC2_SRGB8A1", 8, false, false, false, 4, true},
        {"ETC2_RGBA8", 16, false, false, false, 4},
        {"ETC2_SRGBA8", 16, false, false, false, 4, true},
        {"EAC_R11", 8, false, false, false, 4},
        {"EAC_R11_SNORM", 8, false, false, false, 4},
        {"EAC_RG11", 16, false, false, false, 4},
        {"EAC_RG11_SNORM", 16, false, false, false, 4},
        {"R8", 1, false, false, false},
        {"RG8", 2, false, false, false},
        {"RGBA16_SNORM", 8, false, false, false},
    };
    static_assert(sizeof(table) / sizeof(table[0]) == static_cast<size_t>(Format::Count));
    auto i = static_cast<size_t>(f);
    return i < static_cast<size_t>(Format::Count) ? table[i] : table[0];
}

bool gl_type_packed(uint32_t type) {
    return type == GL_INT_2_10_10_10_REV || type == GL_UNSIGNED_INT_2_10_10_10_REV;
}

uint32_t gl_type_bytes(uint32_t type) {
    switch (type) {
        case GL_BYTE:
        case GL_UNSIGNED_BYTE:
            return 1;
        case GL_SHORT:
        case GL_UNSIGNED_SHORT:
        case GL_HALF_FLOAT:
        case GL_HALF_FLOAT_OES:
            return 2;
        case GL_INT:
        case GL_UNSIGNED_INT:
        case GL_FLOAT:
        case GL_FIXED:
        case GL_INT_2_10_10_10_REV:
        case GL_UNSIGNED_INT_2_10_10_10_REV:
            return 4;
        case 0x140A:  // GL_DOUBLE (desktop GL): read as float (GL 4.6 §10.2.1)
            return 8;
        default:
            return 0;
    }
}

}  // namespace gpusim::gcs
