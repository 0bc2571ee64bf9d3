#include "func/surface_ops.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "common/error.hpp"
#include "func/texel.hpp"

namespace gpusim::func {

void write_surface(GpuMemory& mem, const gcs::WriteSurfacePkt& p) {
    const gcs::SurfaceLayout l = p.dst.layout();
    if (uint64_t(p.x) + p.w > l.width || uint64_t(p.y) + p.h > l.height)
        fail("WRITE_SURFACE of {}x{} at ({}, {}) outside a {}x{} surface", p.w, p.h, p.x, p.y, l.width, l.height);
    uint8_t* base = mem.at(p.dst.address, l.size_bytes());
    const uint32_t bpp = l.bpp;
    for (uint32_t j = 0; j < p.h; ++j)
        for (uint32_t i = 0; i < p.w; ++i)
            std::memcpy(base + l.offset(p.x + i, p.y + j), p.data.data() + (size_t(j) * p.w + i) * bpp, bpp);
}

void copy_surface(GpuMemory& mem, const gcs::CopySurfacePkt& p) {
    const gcs::SurfaceLayout sl = p.src.layout(), dl = p.dst.layout();
    const uint8_t* src = mem.at(p.src.address, sl.size_bytes());
    uint8_t* dst = mem.at(p.dst.address, dl.size_bytes());
    for (uint32_t j = 0; j < p.h; ++j) {
        for (uint32_t i = 0; i < p.w; ++i) {
            const int64_t sx = int64_t(p.src_x) + i, sy = int64_t(p.src_y) + j;
            const int64_t dx = int64_t(p.dst_x) + i, dy = int64_t(p.dst_y) + j;
            // Pixels outside the read buffer are undefined in GL; they are left alone.
            if (sx < 0 || sy < 0 || sx >= sl.width || sy >= sl.height) continue;
            if (dx < 0 || dy < 0 || dx >= dl.width || dy >= dl.height) continue;
            const RGBA c = decode(p.src.format, src + sl.offset(uint32_t(sx), uint32_t(sy)));
            encode(p.dst.format, c, dst + dl.offset(uint32_t(dx), uint32_t(dy)));
        }
    }
}

void generate_mipmaps(GpuMemory& mem, const gcs::TextureDesc& d) {
    for (uint32_t f = 0; f < d.faces; ++f) {
        for (uint32_t l = 1; l < d.levels; ++l) {
            const gcs::SurfaceDesc up = d.level_surface(l - 1, f), dn = d.level_surface(l, f);
            if (!up.valid() || !dn.valid()) fail("GENERATE_MIPMAP: level {} of face {} has no storage", l, f);
            const gcs::SurfaceLayout ul = up.layout(), dl = dn.layout();
            const uint8_t* src = mem.at(up.address, ul.size_bytes());
            uint8_t* dst = mem.at(dn.address, dl.size_bytes());
            const auto uw = int32_t(ul.width), uh = int32_t(ul.height);
            for (uint32_t y = 0; y < dl.height; ++y) {
                for (uint32_t x = 0; x < dl.width; ++x) {
                    // The centre of the destination texel in source texels.
                    const float u = (float(x) + 0.5f) * float(ul.width) / float(dl.width) - 0.5f;
                    const float v = (float(y) + 0.5f) * float(ul.height) / float(dl.height) - 0.5f;
                    const auto i0 = int32_t(std::floor(u)), j0 = int32_t(std::floor(v));
                    const float a = u - float(i0), b = v - float(j0);
                    auto tex = [&](int32_t i, int32_t j) {
                        i = std::clamp(i, 0, uw - 1);
                        j = std::clamp(j, 0, uh - 1);
                        return decode(d.format, src + ul.offset(uint32_t(i), uint32_t(j)));
                    };
                    const RGBA t00 = tex(i0, j0), t10 = tex(i0 + 1, j0), t01 = tex(i0, j0 + 1), t11 = tex(i0 + 1, j0 + 1);
                    RGBA c;
                    for (size_t k = 0; k < 4; ++k)
                        c[k] = (1 - a) * (1 - b) * t00[k] + a * (1 - b) * t10[k] + (1 - a) * b * t01[k] + a * b * t11[k];
                    if (gcs::format_info(d.format).depth) {
                        write_depth(d.format, c[0], dst + dl.offset(x, y));
                    } else {
                        encode(d.format, c, dst + dl.offset(x, y));
                    }
                }
            }
        }
    }
}

Image read_frame(const GpuMemory& mem, const gcs::SurfaceDesc& s) {
    const gcs::SurfaceLayout l = s.layout();
    const uint8_t* p = mem.at(s.address, l.size_bytes());
    Image img;
    img.width = l.width;
    img.height = l.height;
    img.rgb.resize(size_t(l.width) * l.height * 3);
    for (uint32_t row = 0; row < l.height; ++row) {
        const uint32_t y = l.height - 1 - row;  // GL's row 0 is the bottom of the display
        for (uint32_t x = 0; x < l.width; ++x) {
            const RGBA c = decode(s.format, p + l.offset(x, y));
            for (int k = 0; k < 3; ++k) {
                const float v = std::clamp(c[size_t(k)], 0.0f, 1.0f);
                img.rgb[(size_t(row) * l.width + x) * 3 + size_t(k)] = static_cast<uint8_t>(std::lrint(v * 255.0f));
            }
        }
    }
    return img;
}

}  // namespace gpusim::func
