#include "func/surface_ops.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <optional>

#include "common/error.hpp"
#include "func/texel.hpp"

namespace gpusim::func {

void write_surface(GpuMemory& mem, const gcs::WriteSurfacePkt& p) {
    const gcs::SurfaceLayout l = p.dst.layout();
    if (uint64_t(p.x) + p.w > l.width || uint64_t(p.y) + p.h > l.height)
        fail("WRITE_SURFACE of {}x{} at ({}, {}) outside a {}x{} surface", p.w, p.h, p.x, p.y,
             l.width, l.height);
    uint8_t* base = mem.at(p.dst.address, l.size_bytes());
    const uint32_t bpp = l.bpp;
    for (uint32_t j = 0; j < p.h; ++j)
        for (uint32_t i = 0; i < p.w; ++i)
            std::memcpy(base + l.offset(p.x + i, p.y + j),
                        p.data.data() + (size_t(j) * p.w + i) * bpp, bpp);
}

namespace {

// Pixel (x, y) of a surface whose bytes start at `base`: the average of its
// samples (the resolve), or its one texel.
RGBA resolved(const uint8_t* base, const gcs::SurfaceDesc& s, const gcs::SurfaceLayout& l,
              const gcs::SampleGrid& g, int64_t x, int64_t y) {
    if (s.samples <= 1) return decode(s.format, base + l.offset(uint32_t(x), uint32_t(y)));
    RGBA sum{0, 0, 0, 0};
    for (uint32_t k = 0; k < s.samples; ++k) {
        const auto at = g.slot(int32_t(x), int32_t(y), k);
        const RGBA c = decode(s.format, base + l.offset(uint32_t(at[0]), uint32_t(at[1])));
        for (size_t i = 0; i < 4; ++i) sum[i] += c[i];
    }
    for (auto& c : sum) c /= float(s.samples);
    return sum;
}

// A float to GLshort as C converts it in Mesa's accum.c: toward zero, then
// (for a value past the 16 bits) the low 16 bits of the 32-bit integer.
int16_t to_short(float f) {
    if (!(std::fabs(f) < 2147483520.0f)) return 0;  // cvttss2si's 0x80000000, low bits 0
    return int16_t(uint16_t(uint32_t(int32_t(f)) & 0xffff));
}

// GL 2.1 §4.2.4, as Mesa's accum.c computes it on its RGBA_SNORM16
// accumulation buffer: each component an int16 standing for c / 32767,
// changed by integer sums and products that wrap.
void accumulate(GpuMemory& mem, const gcs::CopySurfacePkt& p) {
    using gcs::AccumOp;
    const bool into_accum = p.accum != AccumOp::Return;
    const gcs::SurfaceDesc& acc = into_accum ? p.dst : p.src;
    const gcs::SurfaceDesc& color = into_accum ? p.src : p.dst;
    if (acc.format != gcs::Format::RGBA16_SNORM)
        fail("COPY_SURFACE accumulation on a {} surface: the accumulation buffer is RGBA16_SNORM",
             gcs::format_info(acc.format).name);
    const bool reads_color = p.accum == AccumOp::Accum || p.accum == AccumOp::Load;
    if ((reads_color || p.accum == AccumOp::Return) &&
        (color.samples > 1 || gcs::format_info(color.format).depth ||
         gcs::format_info(color.format).compressed()))
        fail("COPY_SURFACE accumulation with a {} colour surface of {} samples",
             gcs::format_info(color.format).name, color.samples);
    const gcs::SurfaceLayout al = acc.layout();
    uint8_t* abase = mem.at(acc.address, al.size_bytes());
    gcs::SurfaceLayout cl{};
    uint8_t* cbase = nullptr;
    if (reads_color || p.accum == AccumOp::Return) {
        cl = color.layout();
        cbase = mem.at(color.address, cl.size_bytes());
    }
    const int64_t x0 = std::max<int64_t>(0, p.dst_x), y0 = std::max<int64_t>(0, p.dst_y);
    const int64_t x1 = std::min<int64_t>(int64_t(p.dst_x) + p.w, acc.width),
                  y1 = std::min<int64_t>(int64_t(p.dst_y) + p.h, acc.height);
    const float v = p.accum_value;
    // An sRGB colour surface is read and written as sRGB (Mesa's accum.c
    // goes through the renderbuffer's format), alpha as it is.
    const bool srgb = cbase && gcs::format_info(color.format).srgb;
    int16_t clear[4];
    for (size_t i = 0; i < 4; ++i)  // FLOAT_TO_SHORT of the clamped clear value
        clear[i] = int16_t((int32_t(65535.0f * std::clamp(p.accum_clear[i], -1.0f, 1.0f)) - 1) / 2);
    const int16_t incr = to_short(v * 32767.0f);  // ADD's, once for every pixel
    for (int64_t y = y0; y < y1; ++y)
        for (int64_t x = x0; x < x1; ++x) {
            uint8_t* a = abase + al.offset(uint32_t(x), uint32_t(y));
            int16_t s[4];
            std::memcpy(s, a, sizeof s);
            switch (p.accum) {
                case AccumOp::Clear:
                    std::memcpy(s, clear, sizeof s);
                    break;
                case AccumOp::Add:
                    for (auto& c : s) c = int16_t(uint16_t(c + incr));
                    break;
                case AccumOp::Mult:
                    for (auto& c : s) c = to_short(float(c) * v);
                    break;
                case AccumOp::Accum:
                case AccumOp::Load: {
                    RGBA rgba = decode(color.format, cbase + cl.offset(uint32_t(x), uint32_t(y)));
                    if (srgb)
                        for (size_t i = 0; i < 3; ++i) rgba[i] = srgb_to_linear(rgba[i]);
                    const float scale = v * 32767.0f;
                    for (size_t i = 0; i < 4; ++i) {
                        const int16_t add = to_short(rgba[i] * scale);
                        s[i] = p.accum == AccumOp::Load ? add : int16_t(uint16_t(s[i] + add));
                    }
                    break;
                }
                case AccumOp::Return: {
                    uint8_t* c = cbase + cl.offset(uint32_t(x), uint32_t(y));
                    RGBA out = decode(color.format, c);
                    const float scale = v / 32767.0f;
                    for (size_t i = 0; i < 4; ++i)
                        if (p.color_mask & (1u << i))
                            out[i] = srgb && i < 3 ? linear_to_srgb(float(s[i]) * scale)
                                                   : float(s[i]) * scale;
                    encode(color.format, out, c);
                    continue;
                }
                case AccumOp::None:
                    break;
            }
            std::memcpy(a, s, sizeof s);
        }
}

}  // namespace

void copy_surface(GpuMemory& mem, const gcs::CopySurfacePkt& p) {
    if (p.accum != gcs::AccumOp::None) return accumulate(mem, p);
    if (p.dst.samples > 1)
        fail("COPY_SURFACE into a {}-sample surface: copies write single-sample ones",
             p.dst.samples);
    const gcs::SurfaceLayout sl = p.src.layout(), dl = p.dst.layout();
    const uint8_t* src = mem.at(p.src.address, sl.size_bytes());
    uint8_t* dst = mem.at(p.dst.address, dl.size_bytes());
    const gcs::SampleGrid g = p.src.grid();
    const uint32_t samples = p.src.samples, sw = p.source_w(), sh = p.source_h();
    if (samples > 1 && (sw != p.w || sh != p.h))
        fail(
            "COPY_SURFACE: a multisample source is resolved between rectangles of one size, not "
            "{}x{} to {}x{}",
            sw, sh, p.w, p.h);
    const auto width = int64_t(p.src.width), height = int64_t(p.src.height);
    auto texel = [&](int64_t x, int64_t y) {
        return decode(p.src.format, src + sl.offset(uint32_t(x), uint32_t(y)));
    };
    auto pixel = [&](int64_t x, int64_t y) { return resolved(src, p.src, sl, g, x, y); };
    const bool scaled = sw != p.w || sh != p.h;
    // Only the part of the destination rectangle inside the surface (GL
    // leaves pixels outside it alone).
    const int64_t i0 = std::max<int64_t>(0, -int64_t(p.dst_x)),
                  j0 = std::max<int64_t>(0, -int64_t(p.dst_y));
    const int64_t i1 = std::min<int64_t>(p.w, int64_t(dl.width) - p.dst_x),
                  j1 = std::min<int64_t>(p.h, int64_t(dl.height) - p.dst_y);
    // The centre of destination pixel (i, j) in source pixels, and the
    // source pixel nearest it (GL 4.6 §18.3.1).
    auto centre = [&](int64_t i, int64_t j) {
        return std::array<double, 2>{
            double(p.src_x) + (double(i) + 0.5) * double(sw) / double(p.w),
            double(p.src_y) + (double(j) + 0.5) * double(sh) / double(p.h)};
    };
    auto nearest = [&](int64_t i, int64_t j) {
        const auto [u, v] = centre(i, j);
        return std::array<int64_t, 2>{int64_t(std::floor(u)), int64_t(std::floor(v))};
    };
    if (p.aspects) {
        // Depth and/or stencil: nearest, unconverted beyond the formats'
        // precision, sample 0 of a multisample source; the other aspect of
        // each destination texel is kept.
        for (int64_t j = j0; j < j1; ++j)
            for (int64_t i = i0; i < i1; ++i) {
                const auto [sx, sy] = nearest(i, j);
                if (sx < 0 || sy < 0 || sx >= width || sy >= height) continue;
                const auto at = g.slot(int32_t(sx), int32_t(sy), 0);
                const uint8_t* from = src + sl.offset(uint32_t(at[0]), uint32_t(at[1]));
                uint8_t* to =
                    dst + dl.offset(uint32_t(int64_t(p.dst_x) + i), uint32_t(int64_t(p.dst_y) + j));
                if (p.aspects & gcs::kCopyDepth)
                    write_depth(p.dst.format, read_depth(p.src.format, from), to);
                if (p.aspects & gcs::kCopyStencil) {
                    uint8_t s = read_stencil(p.src.format, from);
                    if (p.stencil_mask != 0xff)
                        s = uint8_t((read_stencil(p.dst.format, to) & ~p.stencil_mask) |
                                    (s & p.stencil_mask));
                    write_stencil(p.dst.format, s, to);
                }
            }
        return;
    }
    // One format, one sample, one size: the texels' bytes as they are (what
    // decoding and encoding them again would give, in a fraction of the time).
    const bool raw = !scaled && samples <= 1 && p.src.format == p.dst.format;
    const uint32_t bpp = sl.bpp;
    for (int64_t j = j0; j < j1; ++j) {
        for (int64_t i = i0; i < i1; ++i) {
            const int64_t dx = int64_t(p.dst_x) + i, dy = int64_t(p.dst_y) + j;
            if (raw) {
                const int64_t sx = int64_t(p.src_x) + i, sy = int64_t(p.src_y) + j;
                if (sx < 0 || sy < 0 || sx >= width || sy >= height) continue;
                std::memmove(dst + dl.offset(uint32_t(dx), uint32_t(dy)),
                             src + sl.offset(uint32_t(sx), uint32_t(sy)), bpp);
                continue;
            }
            RGBA c;
            if (!scaled) {
                const int64_t sx = int64_t(p.src_x) + i, sy = int64_t(p.src_y) + j;
                // Pixels outside the read buffer are undefined in GL; they are left alone.
                if (sx < 0 || sy < 0 || sx >= width || sy >= height) continue;
                c = pixel(sx, sy);
            } else {
                if (!p.linear) {
                    const auto [sx, sy] = nearest(i, j);
                    if (sx < 0 || sy < 0 || sx >= width || sy >= height) continue;
                    c = pixel(sx, sy);
                } else {
                    // Bilinear about the centre: its texel corner is half a texel below.
                    const auto [u, v] = centre(i, j);
                    const double uu = u - 0.5, vv = v - 0.5;
                    const auto i0 = int64_t(std::floor(uu)), j0 = int64_t(std::floor(vv));
                    const auto a = float(uu - double(i0)), b = float(vv - double(j0));
                    auto at = [&](int64_t x, int64_t y) {
                        return texel(std::clamp<int64_t>(x, 0, width - 1),
                                     std::clamp<int64_t>(y, 0, height - 1));
                    };
                    const RGBA t00 = at(i0, j0), t10 = at(i0 + 1, j0), t01 = at(i0, j0 + 1),
                               t11 = at(i0 + 1, j0 + 1);
                    for (size_t k = 0; k < 4; ++k)
                        c[k] = (1 - a) * (1 - b) * t00[k] + a * (1 - b) * t10[k] +
                               (1 - a) * b * t01[k] + a * b * t11[k];
                }
            }
            encode(p.dst.format, c, dst + dl.offset(uint32_t(dx), uint32_t(dy)));
        }
    }
}

void generate_mipmaps(GpuMemory& mem, const gcs::TextureDesc& d) {
    // Each level's image is filtered from the level above at its texel
    // centres: bilinearly within an image (a face, or an array's layer), and
    // for a 3D texture between the two slices about the centre's depth too.
    const bool volume = d.type == gcs::TextureType::Tex3D;
    for (uint32_t l = 1; l < d.levels; ++l) {
        const uint32_t up_images = d.level_images(l - 1);
        for (uint32_t f = 0; f < d.level_images(l); ++f) {
            const gcs::SurfaceDesc dn = d.level_surface(l, f);
            // The source images: the same face or layer, or for a volume the
            // two slices either side of the destination slice's centre.
            float w = 0.0f;
            uint32_t z0 = f, z1 = f;
            if (volume) {
                const float z =
                    (float(f) + 0.5f) * float(up_images) / float(d.level_images(l)) - 0.5f;
                const float fz = std::floor(z);
                w = z - fz;
                z0 = uint32_t(std::clamp<int64_t>(int64_t(fz), 0, up_images - 1));
                z1 = uint32_t(std::clamp<int64_t>(int64_t(fz) + 1, 0, up_images - 1));
            }
            const gcs::SurfaceDesc up0 = d.level_surface(l - 1, z0),
                                   up1 = d.level_surface(l - 1, z1);
            if (!up0.valid() || !up1.valid() || !dn.valid())
                fail("GENERATE_MIPMAP: level {} of image {} has no storage", l, f);
            const gcs::SurfaceLayout ul = up0.layout(), dl = dn.layout();
            const uint8_t* src0 = mem.at(up0.address, ul.size_bytes());
            const uint8_t* src1 = mem.at(up1.address, ul.size_bytes());
            uint8_t* dst = mem.at(dn.address, dl.size_bytes());
            const auto uw = int32_t(ul.width), uh = int32_t(ul.height);
            auto bilinear = [&](const uint8_t* src, float u, float v) {
                const auto i0 = int32_t(std::floor(u)), j0 = int32_t(std::floor(v));
                const float a = u - float(i0), b = v - float(j0);
                auto tex = [&](int32_t i, int32_t j) {
                    i = std::clamp(i, 0, uw - 1);
                    j = std::clamp(j, 0, uh - 1);
                    return decode(d.format, src + ul.offset(uint32_t(i), uint32_t(j)));
                };
                const RGBA t00 = tex(i0, j0), t10 = tex(i0 + 1, j0), t01 = tex(i0, j0 + 1),
                           t11 = tex(i0 + 1, j0 + 1);
                RGBA c;
                for (size_t k = 0; k < 4; ++k)
                    c[k] = (1 - a) * (1 - b) * t00[k] + a * (1 - b) * t10[k] +
                           (1 - a) * b * t01[k] + a * b * t11[k];
                return c;
            };
            for (uint32_t y = 0; y < dl.height; ++y) {
                for (uint32_t x = 0; x < dl.width; ++x) {
                    // The centre of the destination texel in source texels.
                    const float u = (float(x) + 0.5f) * float(ul.width) / float(dl.width) - 0.5f;
                    const float v = (float(y) + 0.5f) * float(ul.height) / float(dl.height) - 0.5f;
                    RGBA c = bilinear(src0, u, v);
                    if (volume && z1 != z0) {
                        const RGBA c1 = bilinear(src1, u, v);
                        for (size_t k = 0; k < 4; ++k) c[k] = (1 - w) * c[k] + w * c1[k];
                    }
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
    const gcs::SampleGrid g = s.grid();
    const uint8_t* p = mem.at(s.address, l.size_bytes());
    Image img;
    img.width = s.width;
    img.height = s.height;
    img.rgb.resize(size_t(img.width) * img.height * 3);
    // Formats of a byte per channel, single-sampled: what is read back is the
    // stored byte (b / 255 clamped and rounded to 8 bits is b again, for every
    // b), so the bytes are copied in the channels' order.
    const auto order = [&]() -> std::optional<std::array<uint8_t, 3>> {
        if (s.samples > 1) return std::nullopt;
        switch (s.format) {
            case gcs::Format::RGBA8:
            case gcs::Format::SRGBA8:  // decode gives the stored values too
            case gcs::Format::RGBX8:
                return std::array<uint8_t, 3>{0, 1, 2};
            case gcs::Format::BGRA8:
                return std::array<uint8_t, 3>{2, 1, 0};
            default:
                return std::nullopt;
        }
    }();
    if (order) {
        const auto [r, gr, b] = *order;
        l.runs(0, 0, img.width, img.height, [&](uint64_t off, uint32_t x, uint32_t y, uint32_t n) {
            const uint8_t* q = p + off;
            uint8_t* o = &img.rgb[(size_t(img.height - 1 - y) * img.width + x) * 3];
            for (uint32_t i = 0; i < n; ++i, q += l.bpp, o += 3) {
                o[0] = q[r];
                o[1] = q[gr];
                o[2] = q[b];
            }
        });
        return img;
    }
    for (uint32_t row = 0; row < img.height; ++row) {
        const uint32_t y = img.height - 1 - row;  // GL's row 0 is the bottom of the display
        for (uint32_t x = 0; x < img.width; ++x) {
            const RGBA c = resolved(p, s, l, g, x, y);
            for (int k = 0; k < 3; ++k) {
                const float v = std::clamp(c[size_t(k)], 0.0f, 1.0f);
                img.rgb[(size_t(row) * img.width + x) * 3 + size_t(k)] =
                    static_cast<uint8_t>(std::lrint(v * 255.0f));
            }
        }
    }
    return img;
}

}  // namespace gpusim::func
