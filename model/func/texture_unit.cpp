#include "func/texture_unit.hpp"

#include <GLES3/gl32.h>

#include <algorithm>
#include <bit>
#include <cmath>

#include "common/error.hpp"
#include "func/compressed.hpp"

namespace gpusim::func {

const char* filter_mode_name(FilterMode m) {
    switch (m) {
        case FilterMode::Nearest:
            return "nearest";
        case FilterMode::Bilinear:
            return "bilinear";
        case FilterMode::Trilinear:
            return "trilinear";
        case FilterMode::Anisotropic:
            return "anisotropic";
        case FilterMode::Count:
            break;
    }
    return "?";
}

void TextureCounters::add(const TextureCounters& o) {
    requests += o.requests;
    for (size_t i = 0; i < kFilterModes; ++i) {
        lookups[i] += o.lookups[i];
        texels[i] += o.texels[i];
        probes[i] += o.probes[i];
    }
    shadow_compares += o.shadow_compares;
    shadow_passes += o.shadow_passes;
}

void TextureUnit::bind(uint32_t slot, const gcs::TextureDesc& desc) {
    if (slot >= 256) fail("texture slot {} out of range", slot);
    if (slots_.size() <= slot) slots_.resize(slot + 1);
    Bound& b = slots_[slot];
    b.desc = desc;
    b.levels.clear();
    blocks_.clear();
    b.valid = desc.complete && desc.levels > 0 && desc.format != gcs::Format::None;
    if (!b.valid) return;
    b.bpp = gcs::bytes_per_texel(desc.format);
    b.unorm8 = (desc.format == gcs::Format::RGBA8 || desc.format == gcs::Format::RGBX8) &&
               desc.compare_mode != GL_COMPARE_REF_TO_TEXTURE;
    b.opaque = desc.format == gcs::Format::RGBX8;
    b.compressed = gcs::is_compressed(desc.format);
    b.srgb = gcs::format_info(desc.format).srgb && desc.srgb_decode;
    for (uint32_t l = 0; l < desc.levels; ++l) {
        Level lv;
        const uint32_t w = std::max(1u, desc.width >> l), h = std::max(1u, desc.height >> l);
        const gcs::SampleGrid g =
            desc.grid();  // a multisample texture's level holds its sample slots
        lv.w = w * g.x;
        lv.h = h * g.y;
        lv.layout = gcs::SurfaceLayout(gcs::layout_units(desc.format, w) * g.x,
                                       gcs::layout_units(desc.format, h) * g.y, b.bpp, desc.tile);
        if (desc.layered()) {
            // The layers one after the other from the level's address.
            lv.images = desc.level_images(l);
            lv.layer_bytes = lv.layout.size_bytes();
            lv.address[0] = desc.address[l][0];
            lv.face[0] =
                lv.address[0] ? mem_.at(lv.address[0], lv.layer_bytes * lv.images) : nullptr;
        } else {
            lv.images = desc.faces;
            for (uint32_t f = 0; f < desc.faces; ++f) {
                lv.address[f] = desc.address[l][f];
                lv.face[f] =
                    lv.address[f] ? mem_.at(lv.address[f], lv.layout.size_bytes()) : nullptr;
            }
        }
        b.levels.push_back(lv);
    }
}

void TextureUnit::bound_memory(MemoryRanges& out) const {
    bound_memory(0, uint32_t(slots_.size()), out);
}

void TextureUnit::bound_memory(uint32_t first, uint32_t count, MemoryRanges& out) const {
    for (uint32_t s = first; s < first + count && s < slots_.size(); ++s)
        if (const Bound& b = slots_[s]; b.valid)
            for (const Level& lv : b.levels) {
                if (lv.layer_bytes) {
                    if (lv.address[0]) out.add(lv.address[0], lv.layer_bytes * lv.images);
                    continue;
                }
                for (uint32_t f = 0; f < b.desc.faces; ++f)
                    if (lv.address[f]) out.add(lv.address[f], lv.layout.size_bytes());
            }
}

namespace {

// GL 4.6 §8.14.4 (texture swizzle), applied to a lookup's result.
inline RGBA swizzled(const gcs::TextureDesc& d, const RGBA& c) {
    if (!d.swizzled()) return c;
    RGBA out;
    for (size_t i = 0; i < 4; ++i) {
        const uint8_t s = d.swizzle[i];
        out[i] = s < 4 ? c[s] : s == 4 ? 0.0f : 1.0f;
    }
    return out;
}

inline int32_t ifloor(float x) {
    return static_cast<int32_t>(std::floor(x));
}

int32_t wrap(uint32_t mode, int32_t i, int32_t size) {
    switch (mode) {
        case GL_REPEAT: {
            int32_t m = i % size;
            return m < 0 ? m + size : m;
        }
        case GL_MIRRORED_REPEAT: {
            // ES 3.2 Table 8.20: (size - 1) - mirror((i mod 2size) - size).
            int32_t m = i % (2 * size);
            if (m < 0) m += 2 * size;
            int32_t a = m - size;
            int32_t mirror = a >= 0 ? a : -(1 + a);
            return (size - 1) - mirror;
        }
        case GL_CLAMP_TO_BORDER:
            return i < 0 || i >= size ? -1 : i;  // -1: the border colour
        default:                                 // GL_CLAMP_TO_EDGE
            return std::clamp(i, 0, size - 1);
    }
}

constexpr uint32_t kClamp = 0x2900;                // GL_CLAMP (GL 2.1 compatibility)
constexpr uint32_t kMirrorClamp = 0x8742;          // GL_MIRROR_CLAMP_EXT
constexpr uint32_t kMirrorClampToEdge = 0x8743;    // GL_MIRROR_CLAMP_TO_EDGE (GL 4.4)
constexpr uint32_t kMirrorClampToBorder = 0x8912;  // GL_MIRROR_CLAMP_TO_BORDER_EXT

// The modes that clamp the coordinate itself before the texels are chosen
// (GL 4.6 §8.14.2, Table 8.20 for GL_MIRROR_CLAMP_TO_EDGE; GL 2.1 §3.8.7
// for GL_CLAMP; EXT_texture_mirror_clamp): u (texel units) as they leave it,
// and the wrap that then applies to the texel indices. GL_CLAMP keeps u in
// [0, size], so a linear filter at an edge blends in the border colour
// (nearest stays inside); the mirrored ones take |u| first. The others
// leave u and wrap as they are.
float clamp_coordinate(uint32_t mode, float u, int32_t size, bool linear, uint32_t& index_wrap) {
    const float n = static_cast<float>(size);
    switch (mode) {
        case kClamp:
            index_wrap = linear ? GL_CLAMP_TO_BORDER : GL_CLAMP_TO_EDGE;
            return std::clamp(u, 0.0f, n);
        case kMirrorClamp:
            index_wrap = linear ? GL_CLAMP_TO_BORDER : GL_CLAMP_TO_EDGE;
            return std::min(std::fabs(u), n);
        case kMirrorClampToEdge:
            index_wrap = GL_CLAMP_TO_EDGE;
            return std::min(std::fabs(u), n);
        case kMirrorClampToBorder:
            index_wrap = GL_CLAMP_TO_BORDER;
            return std::min(std::fabs(u), n + 1.0f);
        default:
            index_wrap = mode;
            return u;
    }
}

// An 8-bit unorm channel's value, v / 255 as decode() computes it.
const std::array<float, 256> kUnorm8 = [] {
    std::array<float, 256> t{};
    for (uint32_t i = 0; i < 256; ++i) t[i] = unorm8(uint8_t(i));
    return t;
}();

bool mip_filter(uint32_t f) {
    return f == GL_NEAREST_MIPMAP_NEAREST || f == GL_LINEAR_MIPMAP_NEAREST ||
           f == GL_NEAREST_MIPMAP_LINEAR || f == GL_LINEAR_MIPMAP_LINEAR;
}
bool linear_within_level(uint32_t f) {
    return f == GL_LINEAR || f == GL_LINEAR_MIPMAP_NEAREST || f == GL_LINEAR_MIPMAP_LINEAR;
}
bool linear_between_levels(uint32_t f) {
    return f == GL_NEAREST_MIPMAP_LINEAR || f == GL_LINEAR_MIPMAP_LINEAR;
}

// Cube face selection, ES 3.2 Table 8.19. Returns the face and (sc, tc, |ma|).
uint32_t cube_face(float rx, float ry, float rz, float& sc, float& tc, float& ma) {
    const float ax = std::fabs(rx), ay = std::fabs(ry), az = std::fabs(rz);
    if (ax >= ay && ax >= az) {
        ma = ax;
        if (rx >= 0) {
            sc = -rz;
            tc = -ry;
            return 0;
        }
        sc = rz;
        tc = -ry;
        return 1;
    }
    if (ay >= az) {
        ma = ay;
        if (ry >= 0) {
            sc = rx;
            tc = rz;
            return 2;
        }
        sc = rx;
        tc = -rz;
        return 3;
    }
    ma = az;
    if (rz >= 0) {
        sc = rx;
        tc = -ry;
        return 4;
    }
    sc = -rx;
    tc = -ry;
    return 5;
}

// Projects a direction onto a given face (for derivatives across a quad
// whose lanes fall on several faces).
void on_face(uint32_t face, float rx, float ry, float rz, float& s, float& t) {
    float sc, tc, ma;
    switch (face) {
        case 0:
            sc = -rz, tc = -ry, ma = rx;
            break;
        case 1:
            sc = rz, tc = -ry, ma = -rx;
            break;
        case 2:
            sc = rx, tc = rz, ma = ry;
            break;
        case 3:
            sc = rx, tc = -rz, ma = -ry;
            break;
        case 4:
            sc = rx, tc = -ry, ma = rz;
            break;
        default:
            sc = -rx, tc = -ry, ma = -rz;
            break;
    }
    const float inv = ma != 0.0f ? 1.0f / std::fabs(ma) : 0.0f;
    s = 0.5f * (sc * inv + 1.0f);
    t = 0.5f * (tc * inv + 1.0f);
}

// Seamless cube filtering (GL 4.6 §8.13.1): texel (x, y) of face `face`
// (n x n texels) past an edge is the texel of the adjacent face that the
// direction through its centre selects (at a corner, one of the three).
void seamless_texel(uint32_t& face, int32_t& x, int32_t& y, int32_t n) {
    const float sc = 2.0f * (float(x) + 0.5f) / float(n) - 1.0f,
                tc = 2.0f * (float(y) + 0.5f) / float(n) - 1.0f;
    float rx, ry, rz;  // the direction that Table 8.19 projects to (sc, tc) on `face`
    switch (face) {
        case 0:
            rx = 1, rz = -sc, ry = -tc;
            break;
        case 1:
            rx = -1, rz = sc, ry = -tc;
            break;
        case 2:
            ry = 1, rx = sc, rz = tc;
            break;
        case 3:
            ry = -1, rx = sc, rz = -tc;
            break;
        case 4:
            rz = 1, rx = sc, ry = -tc;
            break;
        default:
            rz = -1, rx = -sc, ry = -tc;
            break;
    }
    float s2, t2, ma;
    face = cube_face(rx, ry, rz, s2, t2, ma);
    x = std::clamp(ifloor(0.5f * (s2 / ma + 1.0f) * float(n)), 0, n - 1);
    y = std::clamp(ifloor(0.5f * (t2 / ma + 1.0f) * float(n)), 0, n - 1);
}

}  // namespace

float TextureUnit::compare(const Bound& b, float dref, float texel) const {
    // Fixed-point depth formats compare against the reference clamped to [0, 1].
    if (b.desc.format != gcs::Format::D32F) dref = std::clamp(dref, 0.0f, 1.0f);
    switch (b.desc.compare_func) {
        case GL_NEVER:
            return 0.0f;
        case GL_LESS:
            return dref < texel ? 1.0f : 0.0f;
        case GL_EQUAL:
            return dref == texel ? 1.0f : 0.0f;
        case GL_LEQUAL:
            return dref <= texel ? 1.0f : 0.0f;
        case GL_GREATER:
            return dref > texel ? 1.0f : 0.0f;
        case GL_NOTEQUAL:
            return dref != texel ? 1.0f : 0.0f;
        case GL_GEQUAL:
            return dref >= texel ? 1.0f : 0.0f;
        default:
            return 1.0f;  // GL_ALWAYS
    }
}

RGBA TextureUnit::fetch(const Bound& b, uint32_t slot, uint32_t level, uint32_t face, int32_t x,
                        int32_t y, FilterMode m) {
    const Level& lv = b.levels[level];
    ++counters_.texels[static_cast<size_t>(m)];
    if (trace_) ++trace_->mode_texels[static_cast<size_t>(m)];
    if (x < 0 || y < 0) return b.desc.border;
    uint64_t base = 0;
    const uint8_t* image = lv.image(face, base);
    if (!image) return {0, 0, 0, 1};
    RGBA c;
    if (b.compressed) {
        // The texel's block is what the caches fetch; it is decoded whole.
        const auto ux = uint32_t(x), uy = uint32_t(y);
        const uint64_t off = lv.layout.offset(ux >> 2, uy >> 2);
        if (trace_) trace_->texel(base + off);
        c = decoded_block(b.desc.format, base + off, image + off)[(uy & 3) * 4 + (ux & 3)];
    } else {
        const uint64_t off = lv.layout.offset(static_cast<uint32_t>(x), static_cast<uint32_t>(y));
        if (trace_) trace_->texel(base + off);
        c = decode(b.desc.format, image + off);
    }
    // sRGB texels are converted to linear before filtering (GL 4.6 §8.24).
    if (b.srgb)
        for (int k = 0; k < 3; ++k) c[size_t(k)] = srgb_to_linear(c[size_t(k)]);
    return c;
}

const RGBA* TextureUnit::decoded_block(gcs::Format f, uint64_t address, const uint8_t* bytes) {
    if (blocks_.empty()) blocks_.resize(kDecodedBlocks);
    DecodedBlock& d = blocks_[(address >> 3) % kDecodedBlocks];
    if (d.address != address || d.format != f) {
        decode_block(f, bytes, d.texel);
        d.address = address;
        d.format = f;
    }
    return d.texel;
}

void TextureUnit::count_probe(FilterMode m) {
    ++counters_.probes[size_t(m)];
    if (trace_) ++trace_->mode_probes[size_t(m)];
}

RGBA TextureUnit::texel(const Bound& b, uint32_t slot, uint32_t level, uint32_t face, int32_t x,
                        int32_t y, const Lookup& l, FilterMode m) {
    RGBA c = fetch(b, slot, level, face, x, y, m);
    if (b.desc.compare_mode == GL_COMPARE_REF_TO_TEXTURE) {
        const float r = compare(b, l.dref, c[0]);
        ++counters_.shadow_compares;
        counters_.shadow_passes += r > 0.0f;
        c = {r, r, r, 1.0f};
    }
    return c;
}

namespace {

// exp(-2 r^2) for r^2 = i / (kEwaLut - 1): the Gaussian weight of the EWA
// filter, indexed by the ellipse function scaled so that its edge is the
// table's last entry (Heckbert 1989, §3.5.8; alpha = 2 as in Mesa).
constexpr int kEwaLut = 1024;
constexpr int kEwaMaxTaps = 1 << 14;  // the most texels one EWA lookup scans
const std::array<float, kEwaLut>& ewa_weights() {
    static const std::array<float, kEwaLut> lut = [] {
        std::array<float, kEwaLut> t{};
        for (int i = 0; i < kEwaLut; ++i)
            t[size_t(i)] = std::exp(-2.0f * float(i) / float(kEwaLut - 1));
        return t;
    }();
    return lut;
}

}  // namespace

// Elliptical weighted average over one level (Heckbert, "Fundamentals of
// Texture Mapping and Image Warping", 1989, §3.5.8): the pixel's footprint
// is the ellipse A u^2 + B u v + C v^2 = F spanned by the derivatives (each
// grown by one texel, the reconstruction filter), and every texel inside it
// is weighted by a Gaussian of its ellipse radius. The ellipse function is
// stepped incrementally across the ellipse's bounding box.
RGBA TextureUnit::ewa(const Bound& b, uint32_t slot, uint32_t level, uint32_t face, float s,
                      float t, const Lookup& l) {
    const Level& lv = b.levels[level];
    const auto w = static_cast<int32_t>(lv.w), h = static_cast<int32_t>(lv.h);
    const float fw = static_cast<float>(w), fh = static_cast<float>(h);
    const float ux = l.dsdx * fw, vx = l.dtdx * fh, uy = l.dsdy * fw, vy = l.dtdy * fh;
    float A = vx * vx + vy * vy + 1.0f;
    float B = -2.0f * (ux * vx + uy * vy);
    float C = ux * ux + uy * uy + 1.0f;
    const float F = A * C - B * B / 4.0f;
    const float d = 4.0f * A * C - B * B;
    const float box_u = 2.0f / d * std::sqrt(d * C * F), box_v = 2.0f / d * std::sqrt(A * d * F);
    const float scale =
        static_cast<float>(kEwaLut - 1) / F;  // the ellipse's edge at the table's end
    A *= scale;
    B *= scale;
    C *= scale;
    const float tu = s * fw + static_cast<float>(l.du) - 0.5f,
                tv = t * fh + static_cast<float>(l.dv) - 0.5f;
    const int32_t u0 = ifloor(tu - box_u), u1 = static_cast<int32_t>(std::ceil(tu + box_u));
    const int32_t v0 = ifloor(tv - box_v), v1 = static_cast<int32_t>(std::ceil(tv + box_v));
    // A footprint larger than any sensible level (the level clamped by
    // MAX_LOD or MAX_LEVEL, or non-finite derivatives) is not scanned texel
    // by texel: one bilinear probe, as at the last level.
    const double taps = (double(box_u) * 2.0 + 2.0) * (double(box_v) * 2.0 + 2.0);
    if (!(taps <= double(kEwaMaxTaps))) {
        count_probe(FilterMode::Anisotropic);
        return filter_level(b, slot, level, face, s, t, true, l, FilterMode::Anisotropic);
    }
    const auto& lut = ewa_weights();
    const float U = static_cast<float>(u0) - tu;
    RGBA num{0, 0, 0, 0};
    float den = 0.0f;
    for (int32_t y = v0; y <= v1; ++y) {
        const float V = static_cast<float>(y) - tv;
        float dq = A * (2.0f * U + 1.0f) + B * V;
        float q = (C * V + B * U) * V + A * U * U;
        for (int32_t x = u0; x <= u1; ++x) {
            if (q < static_cast<float>(kEwaLut)) {
                const float weight = lut[size_t(q >= 0.0f ? static_cast<int32_t>(q) : 0)];
                count_probe(FilterMode::Anisotropic);
                const RGBA c = texel(b, slot, level, face, wrap(b.desc.wrap_s, x, w),
                                     wrap(b.desc.wrap_t, y, h), l, FilterMode::Anisotropic);
                for (size_t k = 0; k < 4; ++k) num[k] += weight * c[k];
                den += weight;
            }
            q += dq;
            dq += 2.0f * A;
        }
    }
    if (den <= 0.0f) {  // no texel inside (a degenerate footprint): one bilinear probe
        count_probe(FilterMode::Anisotropic);
        return filter_level(b, slot, level, face, s, t, true, l, FilterMode::Anisotropic);
    }
    for (auto& c : num) c /= den;
    return num;
}

RGBA TextureUnit::filter_level(const Bound& b, uint32_t slot, uint32_t level, uint32_t face,
                               float s, float t, bool linear, const Lookup& l, FilterMode m) {
    if (b.desc.type != gcs::TextureType::Tex3D)
        return filter_image(b, slot, level, face, s, t, linear, l, m);
    // A 3D level (GL 4.6 §8.14.2): the slice k = floor(w), or for a linear
    // filter the two slices about w - 1/2, blended by its fraction. A slice
    // outside the level (GL_CLAMP_TO_BORDER) is the border colour.
    const Level& lv = b.levels[level];
    const auto d = static_cast<int32_t>(lv.images);
    uint32_t wr = b.desc.wrap_r;
    const float w =
        clamp_coordinate(wr, l.r * static_cast<float>(d) + static_cast<float>(l.dw), d, linear, wr);
    auto slice = [&](int32_t k) {
        const int32_t z = wrap(wr, k, d);
        if (z >= 0) return filter_image(b, slot, level, uint32_t(z), s, t, linear, l, m);
        const uint32_t n = linear ? 4 : 1;
        counters_.texels[size_t(m)] += n;
        if (trace_) trace_->mode_texels[size_t(m)] += n;
        return b.desc.border;
    };
    if (!linear) return slice(ifloor(w));
    const float ww = w - 0.5f;
    const int32_t k0 = ifloor(ww);
    const float c = ww - static_cast<float>(k0);
    RGBA a = slice(k0);
    const RGBA a1 = slice(k0 + 1);
    for (size_t k = 0; k < 4; ++k) a[k] = (1 - c) * a[k] + c * a1[k];
    return a;
}

RGBA TextureUnit::filter_image(const Bound& b, uint32_t slot, uint32_t level, uint32_t face,
                               float s, float t, bool linear, const Lookup& l, FilterMode m,
                               RGBA* corners) {
    const Level& lv = b.levels[level];
    const auto w = static_cast<int32_t>(lv.w), h = static_cast<int32_t>(lv.h);
    const bool cube =
        b.desc.type == gcs::TextureType::Cube || b.desc.type == gcs::TextureType::CubeArray;
    uint32_t ws = cube ? GL_CLAMP_TO_EDGE : b.desc.wrap_s;
    uint32_t wt = cube ? GL_CLAMP_TO_EDGE : b.desc.wrap_t;
    // A rectangle texture's coordinates are in texels already.
    const float sw = b.desc.unnormalized ? 1.0f : static_cast<float>(w),
                th = b.desc.unnormalized ? 1.0f : static_cast<float>(h);
    const float u = clamp_coordinate(ws, s * sw + static_cast<float>(l.du), w, linear, ws),
                v = clamp_coordinate(wt, t * th + static_cast<float>(l.dv), h, linear, wt);
    const bool seamless = cube && b.desc.seamless;
    auto texel = [&](int32_t x, int32_t y) {
        if (seamless && (x < 0 || y < 0 || x >= w || y >= h)) {
            // The same cube's adjacent face (a cube map array's cube is face / 6).
            uint32_t f = face % 6;
            seamless_texel(f, x, y, w);
            return this->texel(b, slot, level, face - face % 6 + f, x, y, l, m);
        }
        return this->texel(b, slot, level, face, wrap(ws, x, w), wrap(wt, y, h), l, m);
    };
    if (!linear) return texel(ifloor(u), ifloor(v));
    const float uu = u - 0.5f, vv = v - 0.5f;
    const int32_t i0 = ifloor(uu), j0 = ifloor(vv);
    const float a = uu - static_cast<float>(i0), bb = vv - static_cast<float>(j0);
    auto blend = [&](const RGBA& t00, const RGBA& t10, const RGBA& t01, const RGBA& t11) {
        RGBA out;
        for (size_t c = 0; c < 4; ++c)
            out[c] = (1 - a) * (1 - bb) * t00[c] + a * (1 - bb) * t10[c] + (1 - a) * bb * t01[c] +
                     a * bb * t11[c];
        return out;
    };
    const bool across = seamless && (i0 < 0 || j0 < 0 || i0 + 1 >= w || j0 + 1 >= h);
    uint64_t base = 0;
    const uint8_t* image = lv.image(face, base);
    if (b.unorm8 && image && !across && !corners) {
        // The common case at speed: four 8-bit texels inside the level (no
        // border), decoded here. The same texels in the same order reach the
        // counters and the warp trace as through fetch, and the same values
        // as decode's (v / 255).
        const int32_t x0 = wrap(ws, i0, w), x1 = wrap(ws, i0 + 1, w), y0 = wrap(wt, j0, h),
                      y1 = wrap(wt, j0 + 1, h);
        if ((x0 | x1 | y0 | y1) >= 0) {
            const uint64_t o[4] = {lv.layout.offset(uint32_t(x0), uint32_t(y0)),
                                   lv.layout.offset(uint32_t(x1), uint32_t(y0)),
                                   lv.layout.offset(uint32_t(x0), uint32_t(y1)),
                                   lv.layout.offset(uint32_t(x1), uint32_t(y1))};
            counters_.texels[size_t(m)] += 4;
            if (trace_) {
                trace_->mode_texels[size_t(m)] += 4;
                for (uint64_t off : o) trace_->texel(base + off);
            }
            const auto& lut = kUnorm8;
            RGBA t[4];
            for (size_t k = 0; k < 4; ++k) {
                const uint8_t* p = image + o[k];
                t[k] = {lut[p[0]], lut[p[1]], lut[p[2]], b.opaque ? 1.0f : lut[p[3]]};
            }
            return blend(t[0], t[1], t[2], t[3]);
        }
    }
    const RGBA t00 = texel(i0, j0), t10 = texel(i0 + 1, j0), t01 = texel(i0, j0 + 1),
               t11 = texel(i0 + 1, j0 + 1);
    if (corners) {
        corners[0] = t00;
        corners[1] = t10;
        corners[2] = t01;
        corners[3] = t11;
    }
    return blend(t00, t10, t01, t11);
}

// The scale factors along x and y (GL 4.6 §8.14.1's rho_x, rho_y): the
// derivatives in texels of the base level (a rectangle's are texels
// already; w counts only for a 3D texture).
void TextureUnit::footprint(const Bound& b, uint32_t base, const Lookup& l, float& px, float& py) {
    const gcs::TextureDesc& d = b.desc;
    const float bw = d.unnormalized ? 1.0f : static_cast<float>(b.levels[base].w),
                bh = d.unnormalized ? 1.0f : static_cast<float>(b.levels[base].h),
                bd = d.type == gcs::TextureType::Tex3D ? static_cast<float>(b.levels[base].images)
                                                       : 0.0f;
    const float dudx = l.dsdx * bw, dvdx = l.dtdx * bh, dudy = l.dsdy * bw, dvdy = l.dtdy * bh;
    const float dwdx = l.drdx * bd, dwdy = l.drdy * bd;
    px = std::sqrt(dudx * dudx + dvdx * dvdx + dwdx * dwdx);
    py = std::sqrt(dudy * dudy + dvdy * dvdy + dwdy * dwdy);
}

// The image a lookup reads (a cube map's face, an array's layer, a cube map
// array's layer-face) and its 2D coordinates on it.
uint32_t TextureUnit::image_of(const gcs::TextureDesc& d, const Lookup& l, float& s, float& t) {
    uint32_t face = 0;
    if (d.type == gcs::TextureType::Cube || d.type == gcs::TextureType::CubeArray) {
        float sc, tc, ma;
        face = cube_face(l.s, l.t, l.r, sc, tc, ma);
        const float inv = ma != 0.0f ? 1.0f / ma : 0.0f;
        s = 0.5f * (sc * inv + 1.0f);
        t = 0.5f * (tc * inv + 1.0f);
    }
    // GL 4.6 §8.14.2: an array's layer is max(0, min(d - 1, floor(r + 1/2))).
    if (d.type == gcs::TextureType::Tex2DArray || d.type == gcs::TextureType::CubeArray) {
        const int32_t layers =
            int32_t(d.type == gcs::TextureType::CubeArray ? d.depth / 6 : d.depth);
        const float r = std::floor(l.layer + 0.5f);
        const int32_t layer = r >= float(layers - 1) ? layers - 1
                              : r > 0.0f             ? static_cast<int32_t>(r)
                                                     : 0;
        face = d.type == gcs::TextureType::CubeArray ? uint32_t(6 * layer) + face : uint32_t(layer);
    }
    return face;
}

// Texel gathering (GL 4.6 §8.14.2, "the four texels i0j1, i1j1, i1j0 and
// i0j0" of a linear filter's footprint at the base level): one component of
// each, after the swizzle; a depth texture's comparisons where it compares.
// textureGatherOffsets moves each texel's footprint by its own offset.
RGBA TextureUnit::gather(uint32_t slot, const Lookup& l, const isa::TexOperands& op) {
    if (slot >= slots_.size() || !slots_[slot].valid) return {0, 0, 0, 0};
    const Bound& b = slots_[slot];
    float s = l.s, t = l.t;
    const uint32_t face = image_of(b.desc, l, s, t);
    const uint32_t base = std::min<uint32_t>(b.desc.base_level, b.levels.size() - 1);
    ++counters_.lookups[size_t(FilterMode::Bilinear)];
    RGBA out;
    RGBA corners[4];  // i0j0, i1j0, i0j1, i1j1
    static constexpr size_t kOrder[4] = {2, 3, 1, 0};
    for (size_t k = 0; k < 4; ++k) {
        if (k > 0 && !op.gather_offsets) break;
        Lookup at = l;
        if (op.gather_offsets) {
            at.du += op.offsets4[k][0];
            at.dv += op.offsets4[k][1];
        }
        count_probe(FilterMode::Bilinear);
        filter_image(b, slot, base, face, s, t, true, at, FilterMode::Bilinear, corners);
        for (size_t c = 0; c < 4; ++c) {
            if (op.gather_offsets && c != k) continue;
            out[c] = swizzled(b.desc, corners[kOrder[c]])[op.component];
        }
    }
    return out;
}

RGBA TextureUnit::lookup(uint32_t slot, const Lookup& l, FilterMode* mode_out) {
    if (slot >= slots_.size() || !slots_[slot].valid) return {0, 0, 0, 1};
    const Bound& b = slots_[slot];
    const gcs::TextureDesc& d = b.desc;
    float s = l.s, t = l.t;
    const uint32_t face = image_of(d, l, s, t);
    const bool cube = d.type == gcs::TextureType::Cube || d.type == gcs::TextureType::CubeArray;
    const uint32_t base = std::min<uint32_t>(d.base_level, b.levels.size() - 1);
    // Scale factor and LOD (§8.14.1).
    float lambda;
    float px = 0, py = 0;
    if (l.explicit_lod) {
        lambda = l.lod;
    } else if (l.have_derivatives) {
        footprint(b, base, l, px, py);
        const float rho = std::max(px, py);
        lambda = std::log2(rho) + l.lod;
    } else {
        lambda = l.lod;  // vertex shading: no derivatives, so level 0 plus the given bias/lod
    }
    const bool anisotropic = d.max_anisotropy > 1.0f && l.have_derivatives && !l.explicit_lod &&
                             mip_filter(d.min_filter);
    if (anisotropic && aniso_ == AnisoFilter::Ewa && !cube && d.type != gcs::TextureType::Tex3D) {
        // EXT_texture_filter_anisotropic: the level follows the footprint's
        // minor axis, lengthened where the ratio of the axes exceeds the
        // maximum anisotropy; the ellipse is then filtered within that one
        // level (Mesa's EWA, which does not blend two levels).
        float pmin2 = std::min(px, py) * std::min(px, py);
        const float pmax2 = std::max(px, py) * std::max(px, py),
                    e2 = d.max_anisotropy * d.max_anisotropy;
        if (pmin2 * e2 < pmax2) pmin2 = pmax2 / e2;
        lambda = 0.5f * std::log2(pmin2) + l.lod + d.lod_bias;
        lambda = std::clamp(lambda, d.min_lod, d.max_lod);
        const uint32_t last = std::min<uint32_t>(static_cast<uint32_t>(b.levels.size() - 1),
                                                 std::max(base, d.max_level));
        uint32_t level = base;
        if (lambda > 0.0f)
            level = std::min(last, base + static_cast<uint32_t>(std::min(lambda, 64.0f)));
        if (mode_out) *mode_out = FilterMode::Anisotropic;
        ++counters_.lookups[size_t(FilterMode::Anisotropic)];
        if (level < last) return ewa(b, slot, level, face, s, t, l);
        // The footprint covers the whole last level: one probe of it.
        count_probe(FilterMode::Anisotropic);
        return filter_level(b, slot, last, face, s, t, linear_within_level(d.min_filter), l,
                            FilterMode::Anisotropic);
    }
    // Anisotropy by probes: up to max-anisotropy probes along the major axis.
    uint32_t probes = 1;
    if (anisotropic) {
        const float pmax = std::max(px, py), pmin = std::min(px, py);
        if (pmin > 0.0f) {
            probes = static_cast<uint32_t>(
                std::min(std::ceil(pmax / pmin), std::floor(d.max_anisotropy)));
            probes = std::max(1u, probes);
            lambda = std::log2(pmax / static_cast<float>(probes)) + l.lod;
        }
    }
    lambda += d.lod_bias;
    lambda = std::clamp(lambda, d.min_lod, d.max_lod);
    if (std::isnan(lambda)) lambda = d.max_lod < 0 ? d.max_lod : std::max(0.0f, d.min_lod);
    const bool min_mip_nearest =
        d.min_filter == GL_NEAREST_MIPMAP_NEAREST || d.min_filter == GL_NEAREST_MIPMAP_LINEAR;
    const float c = d.mag_filter == GL_LINEAR && min_mip_nearest ? 0.5f : 0.0f;
    const bool minifying = lambda > c;
    const uint32_t filter = minifying ? d.min_filter : d.mag_filter;
    const bool linear = linear_within_level(filter);
    const uint32_t q =
        std::min<uint32_t>(static_cast<uint32_t>(b.levels.size() - 1), std::max(base, d.max_level));

    FilterMode mode = linear ? FilterMode::Bilinear : FilterMode::Nearest;
    uint32_t d1 = base, d2 = base;
    float frac = 0.0f;
    bool two_levels = false;
    if (minifying && mip_filter(filter)) {
        if (linear_between_levels(filter)) {
            const float lv = static_cast<float>(base) + lambda;
            if (lv >= static_cast<float>(q)) {
                d1 = d2 = q;
            } else {
                d1 = static_cast<uint32_t>(std::floor(lv));
                d2 = d1 + 1;
                frac = lv - std::floor(lv);
                two_levels = true;
            }
            mode = FilterMode::Trilinear;
        } else {
            uint32_t lvl = base;
            if (lambda > 0.5f) lvl = base + static_cast<uint32_t>(std::ceil(lambda + 0.5f)) - 1;
            d1 = d2 = std::min(lvl, q);
        }
    }
    if (probes > 1) mode = FilterMode::Anisotropic;
    if (mode_out) *mode_out = mode;
    ++counters_.lookups[static_cast<size_t>(mode)];

    auto probe = [&](float ps, float pt) {
        count_probe(mode);
        RGBA a = filter_level(b, slot, d1, face, ps, pt, linear, l, mode);
        if (!two_levels || frac == 0.0f) return a;
        RGBA bb = filter_level(b, slot, d2, face, ps, pt, linear, l, mode);
        for (size_t k = 0; k < 4; ++k) a[k] = (1 - frac) * a[k] + frac * bb[k];
        return a;
    };
    if (probes == 1) return probe(s, t);
    // Probes spread evenly along the footprint's major axis.
    const bool x_major = px >= py;
    const float as = x_major ? l.dsdx : l.dsdy, at = x_major ? l.dtdx : l.dtdy;
    RGBA acc{0, 0, 0, 0};
    for (uint32_t i = 0; i < probes; ++i) {
        const float off = (static_cast<float>(i) + 0.5f) / static_cast<float>(probes) - 0.5f;
        RGBA p = probe(s + off * as, t + off * at);
        for (size_t k = 0; k < 4; ++k) acc[k] += p[k];
    }
    for (auto& x : acc) x /= static_cast<float>(probes);
    return acc;
}

void TextureUnit::sample(const Request& r, float* const out[4]) {
    ++counters_.requests;
    const isa::TexOperands& op = *r.op;
    const uint32_t slot = op.slot;
    const bool cube = op.dim == isa::TexOperands::Cube || op.dim == isa::TexOperands::CubeArray;
    if (trace_ && slot < slots_.size() && slots_[slot].valid)
        trace_->format = static_cast<uint8_t>(slots_[slot].desc.format);
    uint32_t e = 0;
    const float* lodbias = nullptr;
    const float* dref = nullptr;
    if (op.lod == isa::TexOperands::Bias || op.lod == isa::TexOperands::Explicit ||
        op.lod == isa::TexOperands::Fetch)
        lodbias = r.extra[e++];
    if (op.shadow) dref = r.extra[e++];
    const float* grad[6] = {};
    if (op.lod == isa::TexOperands::Grad) {
        const uint32_t dims = cube || op.dim == isa::TexOperands::D3 ? 3 : 2;
        for (uint32_t k = 0; k < 2 * dims; ++k) grad[k] = r.extra[e++];
    }
    // A run-time offset's components (integers), after everything else.
    const float* dyn_offset[3] = {};
    if (op.dyn_offset)
        for (uint32_t k = 0; k < 3 && e < r.num_extra; ++k) dyn_offset[k] = r.extra[e++];
    auto offset = [&](uint32_t k, uint32_t lane) {
        return op.offset[k] + (dyn_offset[k] ? std::bit_cast<int32_t>(dyn_offset[k][lane]) : 0);
    };

    if (op.lod == isa::TexOperands::Fetch) {
        // texelFetch: integer coordinates and level, no filtering.
        for (uint32_t l = 0; l < r.width; ++l) {
            if (!((r.mask >> l) & 1)) continue;
            RGBA c{0, 0, 0, 0};
            if (slot < slots_.size() && slots_[slot].valid) {
                const Bound& b = slots_[slot];
                // texelFetchOffset: the offset is added to the coordinates
                // (GL 4.6 §11.1.3.2).
                auto x = std::bit_cast<int32_t>(r.coord[0][l]) + op.offset[0],
                     y = std::bit_cast<int32_t>(r.coord[1][l]) + op.offset[1];
                // A 3D texture's slice (offset too) or an array's layer.
                int32_t z = 0;
                if (op.dim == isa::TexOperands::D3 || op.dim == isa::TexOperands::D2Array)
                    z = std::bit_cast<int32_t>(r.coord[2][l]) +
                        (op.dim == isa::TexOperands::D3 ? op.offset[2] : 0);
                auto lvl = std::bit_cast<int32_t>(lodbias[l]);
                if (b.desc.samples > 1) {
                    // texelFetch(sampler2DMS, p, s): sample s of pixel p, at its slot
                    // (an out-of-range pixel or sample reads 0, GL 4.6 §11.1.3.2).
                    const auto s = uint32_t(lvl);
                    const gcs::SampleGrid g = b.desc.grid();
                    const bool ok = lvl >= 0 && s < b.desc.samples && x >= 0 && y >= 0 &&
                                    uint32_t(x) < b.desc.width && uint32_t(y) < b.desc.height;
                    const auto at = g.slot(x, y, s);
                    x = ok ? at[0] : -1;
                    y = ok ? at[1] : -1;
                    lvl = 0;
                }
                const bool z_ok =
                    !b.desc.layered() || (lvl >= 0 && uint32_t(lvl) < b.levels.size() && z >= 0 &&
                                          uint32_t(z) < b.levels[size_t(lvl)].images);
                if (lvl >= 0 && uint32_t(lvl) < b.levels.size() && x >= 0 && y >= 0 && z_ok &&
                    uint32_t(x) < b.levels[size_t(lvl)].w &&
                    uint32_t(y) < b.levels[size_t(lvl)].h) {
                    ++counters_.lookups[size_t(FilterMode::Nearest)];
                    count_probe(FilterMode::Nearest);
                    c = fetch(b, slot, uint32_t(lvl), b.desc.layered() ? uint32_t(z) : 0, x, y,
                              FilterMode::Nearest);
                }
                c = swizzled(b.desc, c);
            }
            for (int k = 0; k < 4; ++k) out[k][l] = c[size_t(k)];
        }
        return;
    }

    // Per-lane coordinates after the projective divide.
    alignas(64) float S[isa::kMaxWarpWidth], T[isa::kMaxWarpWidth], R[isa::kMaxWarpWidth],
        D[isa::kMaxWarpWidth], A[isa::kMaxWarpWidth];
    // (s, t), a cube's or a 3D texture's r, and an array's layer: the
    // third coordinate of a 2D array, the fourth of a cube map array.
    const bool array = op.dim == isa::TexOperands::D2Array;
    const bool has_r = cube || op.dim == isa::TexOperands::D3;
    for (uint32_t l = 0; l < r.width; ++l) {
        float q = op.proj ? r.coord[r.num_coords - 1][l] : 1.0f;
        float inv = op.proj ? 1.0f / q : 1.0f;
        S[l] = r.coord[0][l] * inv;
        T[l] = r.coord[1][l] * inv;
        R[l] = has_r && r.num_coords > 2 ? r.coord[2][l] * (cube ? 1.0f : inv) : 0.0f;
        A[l] = array && r.num_coords > 2                                   ? r.coord[2][l]
               : op.dim == isa::TexOperands::CubeArray && r.num_coords > 3 ? r.coord[3][l]
                                                                           : 0.0f;
        D[l] = dref ? dref[l] * inv : 0.0f;
    }
    for (uint32_t l = 0; l < r.width; ++l) {
        if (!((r.mask >> l) & 1)) continue;
        Lookup lk;
        lk.s = S[l];
        lk.t = T[l];
        lk.du = offset(0, l);
        lk.dv = offset(1, l);
        lk.dw = offset(2, l);
        lk.r = R[l];
        lk.layer = A[l];
        lk.dref = D[l];
        if (op.lod == isa::TexOperands::Explicit) {
            lk.lod = lodbias[l];
            lk.explicit_lod = true;
        } else if (op.lod == isa::TexOperands::Grad) {
            // Gradients are given for the coordinates; cube maps use the first two.
            lk.dsdx = grad[0][l];
            lk.dtdx = grad[1][l];
            const uint32_t dims = cube || op.dim == isa::TexOperands::D3 ? 3 : 2;
            lk.dsdy = grad[dims][l];
            lk.dtdy = grad[dims + 1][l];
            if (op.dim == isa::TexOperands::D3) {
                lk.drdx = grad[2][l];
                lk.drdy = grad[5][l];
            }
            lk.have_derivatives = true;
        } else if (r.quads) {
            // One LOD per quad, from the differences across its top row and
            // left column (coarse derivatives), as llvmpipe computes them.
            const uint32_t q0 = l & ~3u;
            float s0 = S[q0], t0 = T[q0], s1 = S[q0 + 1], t1 = T[q0 + 1], s2 = S[q0 + 2],
                  t2 = T[q0 + 2];
            if (cube) {
                float sc, tc, ma;
                const uint32_t f0 = cube_face(S[q0], T[q0], R[q0], sc, tc, ma);
                on_face(f0, S[q0], T[q0], R[q0], s0, t0);
                on_face(f0, S[q0 + 1], T[q0 + 1], R[q0 + 1], s1, t1);
                on_face(f0, S[q0 + 2], T[q0 + 2], R[q0 + 2], s2, t2);
            }
            lk.dsdx = s1 - s0;
            lk.dtdx = t1 - t0;
            lk.dsdy = s2 - s0;
            lk.dtdy = t2 - t0;
            if (op.dim == isa::TexOperands::D3) {
                lk.drdx = R[q0 + 1] - R[q0];
                lk.drdy = R[q0 + 2] - R[q0];
            }
            lk.have_derivatives = true;
            if (op.lod == isa::TexOperands::Bias) lk.lod = lodbias[l];
        } else if (op.lod == isa::TexOperands::Bias) {
            lk.lod = 0.0f;  // no derivatives outside fragment shading; bias is ignored
        }
        if (op.query == isa::TexOperands::Gather) {
            const RGBA c = gather(slot, lk, op);
            for (int k = 0; k < 4; ++k) out[k][l] = c[size_t(k)];
            continue;
        }
        if (op.query == isa::TexOperands::LodQuery) {
            const std::array<float, 2> q = query_lod(slot, lk);
            out[0][l] = q[0];
            out[1][l] = q[1];
            out[2][l] = out[3][l] = 0.0f;
            continue;
        }
        RGBA c = lookup(slot, lk);
        if (slot < slots_.size() && slots_[slot].valid) c = swizzled(slots_[slot].desc, c);
        for (int k = 0; k < 4; ++k) out[k][l] = c[size_t(k)];
    }
}

// ARB_texture_query_lod: y is the computed level of detail relative to the
// base level (lambda of GL 4.6 §8.14.1, biased, before its clamp); x the
// level a lookup would access: 0 without mipmaps, the nearest level
// ("ceil(lambda + 0.5) - 1") for *_MIPMAP_NEAREST, and lambda clamped to
// [0, q - base] for *_MIPMAP_LINEAR, where the fraction is the blend.
std::array<float, 2> TextureUnit::query_lod(uint32_t slot, const Lookup& l) const {
    if (slot >= slots_.size() || !slots_[slot].valid) return {0.0f, 0.0f};
    const Bound& b = slots_[slot];
    const gcs::TextureDesc& d = b.desc;
    const uint32_t base = std::min<uint32_t>(d.base_level, b.levels.size() - 1);
    float lambda = 0.0f;
    if (l.have_derivatives) {
        float px, py;
        footprint(b, base, l, px, py);
        lambda = std::log2(std::max(px, py));
    }
    lambda += l.lod + d.lod_bias;
    const float clamped = std::clamp(lambda, d.min_lod, d.max_lod);
    const uint32_t q =
        std::min<uint32_t>(static_cast<uint32_t>(b.levels.size() - 1), std::max(base, d.max_level));
    const float last = static_cast<float>(q - base);
    float level = 0.0f;
    if (mip_filter(d.min_filter)) {
        if (linear_between_levels(d.min_filter))
            level = std::clamp(clamped, 0.0f, last);
        else
            level =
                std::clamp(clamped > 0.5f ? std::ceil(clamped + 0.5f) - 1.0f : 0.0f, 0.0f, last);
    }
    return {level, lambda};
}

// The levels from the base to q = min(the last present, max(base, MAX_LEVEL))
// (GL 4.6 §8.14.3), as Mesa's sampler views count them.
uint32_t TextureUnit::levels(uint32_t slot) {
    if (slot >= slots_.size() || !slots_[slot].valid) return 0;
    const Bound& b = slots_[slot];
    const auto present = static_cast<uint32_t>(b.levels.size());
    const uint32_t base = std::min(b.desc.base_level, present - 1);
    const uint32_t q = std::min(present - 1, std::max(base, b.desc.max_level));
    return q - base + 1;
}

void TextureUnit::size(uint32_t slot, int32_t lod, uint32_t out[3]) {
    out[0] = out[1] = out[2] = 0;
    if (slot >= slots_.size() || !slots_[slot].valid || lod < 0) return;
    const Bound& b = slots_[slot];
    const uint32_t lvl = b.desc.base_level + static_cast<uint32_t>(lod);
    if (lvl >= b.levels.size()) return;
    // In texels (pixels of a multisample texture, whose layout holds their sample slots).
    out[0] = b.levels[lvl].w / b.desc.grid().x;
    out[1] = b.levels[lvl].h / b.desc.grid().y;
    // A 3D level's depth, an array's layers (a cube map array's cubes).
    out[2] = !b.desc.layered()                            ? 1
             : b.desc.type == gcs::TextureType::CubeArray ? b.levels[lvl].images / 6
                                                          : b.levels[lvl].images;
}

}  // namespace gpusim::func
