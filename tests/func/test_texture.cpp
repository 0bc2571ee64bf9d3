// The texture unit against OpenGL ES 3.2 §8.14-8.15 and
// EXT_texture_filter_anisotropic: filters against hand-computed texel blends,
// LOD selection on known derivatives, wrap modes, cube faces, shadow
// compare, and anisotropic filtering (Mesa's EWA and the probe
// approximation) on known footprints.

#include <GLES3/gl32.h>
#include <gtest/gtest.h>

#include <bit>
#include <cmath>

#include "func/texel.hpp"
#include "func/texture_unit.hpp"

using namespace gpusim;
using namespace gpusim::func;

namespace {

struct Tex {
    explicit Tex(AnisoFilter aniso = AnisoFilter::Ewa) : tu(mem, aniso) {}
    GpuMemory mem;
    TextureUnit tu;
    gcs::TextureDesc d;
    uint64_t next = GpuMemory::kBase + 0x10000;

    // A 2D RGBA8 texture of w x h with `levels` levels; level l texel (x, y)
    // gets colour fn(l, x, y).
    template <typename Fn>
    void make(uint32_t w, uint32_t h, uint32_t levels, Fn fn, gcs::Format f = gcs::Format::RGBA8,
              uint32_t faces = 1) {
        d = gcs::TextureDesc{};
        d.type = faces == 6 ? gcs::TextureType::Cube : gcs::TextureType::Tex2D;
        d.format = f;
        d.complete = true;
        d.levels = uint8_t(levels);
        d.faces = uint8_t(faces);
        d.width = w;
        d.height = h;
        d.tile = {4, 4};
        for (uint32_t l = 0; l < levels; ++l) {
            const uint32_t lw = std::max(1u, w >> l), lh = std::max(1u, h >> l);
            gcs::SurfaceLayout lay(lw, lh, gcs::bytes_per_texel(f), d.tile);
            for (uint32_t fc = 0; fc < faces; ++fc) {
                d.address[l][fc] = next;
                next += (lay.size_bytes() + 4095) & ~uint64_t(4095);
                for (uint32_t y = 0; y < lh; ++y)
                    for (uint32_t x = 0; x < lw; ++x) {
                        uint8_t* p = mem.at(d.address[l][fc] + lay.offset(x, y), 16);
                        if (gcs::format_info(f).depth)
                            write_depth(f, fn(l + fc * 100, x, y)[0], p);
                        else
                            encode(f, fn(l + fc * 100, x, y), p);
                    }
            }
        }
        d.min_filter = GL_NEAREST;
        d.mag_filter = GL_NEAREST;
        d.wrap_s = d.wrap_t = GL_CLAMP_TO_EDGE;
    }
    // A layered RGBA8 texture (3D, 2D array or cube map array) of one level
    // of `images` w x h images; image k texel (x, y) gets fn(k, x, y).
    template <typename Fn>
    void make_layered(gcs::TextureType type, uint32_t w, uint32_t h, uint32_t images, Fn fn) {
        d = gcs::TextureDesc{};
        d.type = type;
        d.format = gcs::Format::RGBA8;
        d.complete = true;
        d.levels = 1;
        d.width = w;
        d.height = h;
        d.depth = images;
        d.tile = {4, 4};
        d.address[0][0] = next;
        for (uint32_t k = 0; k < images; ++k) {
            const gcs::SurfaceDesc img = d.level_surface(0, k);
            const gcs::SurfaceLayout lay = img.layout();
            for (uint32_t y = 0; y < h; ++y)
                for (uint32_t x = 0; x < w; ++x)
                    encode(d.format, fn(k, x, y), mem.at(img.address + lay.offset(x, y), 4));
        }
        next += (d.level_surface(0).layout().size_bytes() * images + 4095) & ~uint64_t(4095);
        d.min_filter = GL_NEAREST;
        d.mag_filter = GL_NEAREST;
        d.wrap_s = d.wrap_t = d.wrap_r = GL_CLAMP_TO_EDGE;
    }
    void bind() { tu.bind(0, d); }
    RGBA at(float s, float t, float lod = 0, bool explicit_lod = true) {
        bind();
        TextureUnit::Lookup l;
        l.s = s;
        l.t = t;
        l.lod = lod;
        l.explicit_lod = explicit_lod;
        return tu.lookup(0, l);
    }
};

// A checker of grey values: texel (x, y) = (x * 16 + y) / 255.
RGBA grey(uint32_t, uint32_t x, uint32_t y) {
    const float v = float(x * 16 + y) / 255.0f;
    return {v, v, v, 1.0f};
}

}  // namespace

TEST(Texture, NearestPicksTheTexelContainingTheCoordinate) {
    Tex t;
    t.make(8, 8, 1, grey);
    // u = s * 8: s = 0.3 -> u = 2.4 -> texel 2; t = 0.7 -> 5.6 -> texel 5.
    EXPECT_FLOAT_EQ(t.at(0.3f, 0.7f)[0], (2 * 16 + 5) / 255.0f);
    EXPECT_FLOAT_EQ(t.at(0.0f, 0.0f)[0], 0.0f);
    EXPECT_FLOAT_EQ(t.at(0.999f, 0.999f)[0], (7 * 16 + 7) / 255.0f);
}

TEST(Texture, BilinearIsTheHandComputedBlend) {
    Tex t;
    t.make(8, 8, 1, grey);
    t.d.mag_filter = GL_LINEAR;
    // u = 0.3 * 8 - 0.5 = 1.9: i0 = 1, alpha = 0.9; v = 0.7 * 8 - 0.5 = 5.1: j0 = 5, beta = 0.1.
    auto g = [](int x, int y) { return float(x * 16 + y) / 255.0f; };
    const float a = 0.9f, b = 0.1f;
    const float want = (1 - a) * (1 - b) * g(1, 5) + a * (1 - b) * g(2, 5) + (1 - a) * b * g(1, 6) +
                       a * b * g(2, 6);
    EXPECT_NEAR(t.at(0.3f, 0.7f, -1)[0], want, 1e-6);
    // At a texel centre bilinear gives that texel exactly.
    EXPECT_NEAR(t.at(2.5f / 8, 3.5f / 8, -1)[0], g(2, 3), 1e-6);
}

TEST(Texture, LodSelectsLevelsAndTrilinearBlendsThem) {
    Tex t;
    // Level l is a flat colour l * 0.1, so the result shows the level.
    t.make(16, 16, 5, [](uint32_t l, uint32_t, uint32_t) {
        return RGBA{0.1f * float(l), 0, 0, 1};
    });
    t.d.min_filter = GL_NEAREST_MIPMAP_NEAREST;
    t.d.mag_filter = GL_NEAREST;
    // §8.14.3: level = ceil(lambda + 1/2) - 1 for lambda > 1/2.
    EXPECT_NEAR(t.at(0.5f, 0.5f, 0.4f)[0], 0.0f, 1e-6);
    EXPECT_NEAR(t.at(0.5f, 0.5f, 0.6f)[0], 0.1f, 1e-2);
    EXPECT_NEAR(t.at(0.5f, 0.5f, 1.49f)[0], 0.1f, 1e-2);
    EXPECT_NEAR(t.at(0.5f, 0.5f, 1.51f)[0], 0.2f, 1e-2);
    EXPECT_NEAR(t.at(0.5f, 0.5f, 9.0f)[0], 0.4f, 1e-2);  // clamped to the last level
    t.d.min_filter = GL_LINEAR_MIPMAP_LINEAR;
    t.d.mag_filter = GL_LINEAR;
    EXPECT_NEAR(t.at(0.5f, 0.5f, 1.25f)[0], 0.75f * 0.1f + 0.25f * 0.2f, 2e-3);
    EXPECT_NEAR(t.at(0.5f, 0.5f, 2.5f)[0], 0.25f, 2e-3);
}

TEST(Texture, LodFromDerivatives) {
    Tex t;
    t.make(64, 64, 7, [](uint32_t l, uint32_t, uint32_t) {
        return RGBA{0.1f * float(l), 0, 0, 1};
    });
    t.d.min_filter = GL_NEAREST_MIPMAP_NEAREST;
    t.bind();
    TextureUnit::Lookup l;
    l.s = l.t = 0.5f;
    l.have_derivatives = true;
    // rho = max(|(du/dx, dv/dx)|, |(du/dy, dv/dy)|) in texels: 4 -> lambda = 2 -> level 2.
    l.dsdx = 4.0f / 64;
    l.dtdy = 1.0f / 64;
    EXPECT_NEAR(t.tu.lookup(0, l)[0], 0.2f, 1e-2);
    // sqrt(3^2 + 4^2) = 5 texels: lambda = log2(5) = 2.32 -> ceil(2.82) - 1 = 2.
    l.dsdx = 3.0f / 64;
    l.dtdx = 4.0f / 64;
    EXPECT_NEAR(t.tu.lookup(0, l)[0], 0.2f, 1e-2);
    // 0.5 texel per pixel magnifies: level 0.
    l.dsdx = 0.5f / 64;
    l.dtdx = 0;
    l.dtdy = 0.5f / 64;
    FilterMode mode;
    EXPECT_NEAR(t.tu.lookup(0, l, &mode)[0], 0.0f, 1e-6);
    EXPECT_EQ(mode, FilterMode::Nearest);
}

TEST(Texture, WrapModes) {
    Tex t;
    t.make(4, 4, 1, grey);
    auto g = [](int x, int y) { return float(x * 16 + y) / 255.0f; };
    t.d.wrap_s = GL_REPEAT;
    t.d.wrap_t = GL_REPEAT;
    EXPECT_FLOAT_EQ(t.at(1.3f, -0.3f)[0], g(1, 2));  // 5.2 -> 1; -1.2 -> -2 mod 4 = 2
    t.d.wrap_s = GL_MIRRORED_REPEAT;
    t.d.wrap_t = GL_MIRRORED_REPEAT;
    EXPECT_FLOAT_EQ(t.at(1.3f, -0.3f)[0],
                    g(2, 1));  // 5 -> 3 - mirror(5 - 4) = 2; -2 -> 3 - mirror(2 - 4) = 1
    t.d.wrap_s = GL_CLAMP_TO_EDGE;
    t.d.wrap_t = GL_CLAMP_TO_EDGE;
    EXPECT_FLOAT_EQ(t.at(1.3f, -0.3f)[0], g(3, 0));
}

// The modes that clamp the coordinate before the texels are chosen.
// GL_MIRROR_CLAMP_TO_EDGE (GL 4.6 Table 8.20): |u| clamped to the edge
// texels. GL_CLAMP (GL 2.1 §3.8.7): s clamped to [0, 1], so a linear filter
// at the edge blends the edge texel with the border colour half and half,
// and nearest picks the edge texel. GL_MIRROR_CLAMP_TO_BORDER_EXT: |u|, the
// border beyond the edge.
TEST(Texture, ClampingWrapModesClampTheCoordinateFirst) {
    Tex t;
    t.make(4, 4, 1, grey);
    auto g = [](int x, int y) { return float(x * 16 + y) / 255.0f; };
    t.d.border = {1, 0, 0, 1};
    t.d.wrap_s = 0x8743;  // GL_MIRROR_CLAMP_TO_EDGE
    t.d.wrap_t = GL_CLAMP_TO_EDGE;
    EXPECT_FLOAT_EQ(t.at(-0.3f, 0.1f)[0], g(1, 0));  // |-1.2| = 1.2 -> texel 1
    EXPECT_FLOAT_EQ(t.at(-1.7f, 0.1f)[0], g(3, 0));  // |-6.8| clamped to the edge
    t.d.wrap_s = 0x8912;                             // GL_MIRROR_CLAMP_TO_BORDER_EXT
    EXPECT_FLOAT_EQ(t.at(-0.3f, 0.1f)[0], g(1, 0));
    EXPECT_EQ(t.at(-1.7f, 0.1f), (RGBA{1, 0, 0, 1}));  // beyond the edge: the border
    t.d.wrap_s = 0x2900;                               // GL_CLAMP
    EXPECT_FLOAT_EQ(t.at(1.5f, 0.1f)[0], g(3, 0));     // nearest: the edge texel
    t.d.min_filter = t.d.mag_filter = GL_LINEAR;
    t.d.wrap_t = 0x2900;
    // s = 1: u = 4, between texel 3 and the border; t = 0.5: between rows 1 and 2.
    const RGBA c = t.at(1.0f, 0.5f);
    EXPECT_NEAR(c[0], 0.5f * (g(3, 1) + g(3, 2)) / 2 + 0.5f, 1e-5f);
    EXPECT_NEAR(c[1], 0.5f * (g(3, 1) + g(3, 2)) / 2, 1e-5f);
}

TEST(Texture, CubeFacesFollowTheMajorAxis) {
    Tex t;
    t.make(
        4, 4, 1,
        [](uint32_t l, uint32_t, uint32_t) {
            return RGBA{float(l / 100) / 8.0f, 0, 0, 1};
        },
        gcs::Format::RGBA8, 6);
    auto face = [&](float x, float y, float z) {
        t.bind();
        TextureUnit::Lookup l;
        l.s = x, l.t = y, l.r = z;
        l.explicit_lod = true;
        return int(std::lround(t.tu.lookup(0, l)[0] * 8.0f));
    };
    EXPECT_EQ(face(1, 0.2f, 0.3f), 0);   // +X
    EXPECT_EQ(face(-1, 0.2f, 0.3f), 1);  // -X
    EXPECT_EQ(face(0.1f, 2, 0.3f), 2);   // +Y
    EXPECT_EQ(face(0.1f, -2, 0.3f), 3);  // -Y
    EXPECT_EQ(face(0.1f, 0.2f, 3), 4);   // +Z
    EXPECT_EQ(face(0.1f, 0.2f, -3), 5);  // -Z
}

TEST(Texture, ShadowCompareBeforeFiltering) {
    Tex t;
    t.make(
        2, 1, 1,
        [](uint32_t, uint32_t x, uint32_t) {
            return RGBA{x ? 0.75f : 0.25f, 0, 0, 1};
        },
        gcs::Format::D24X8);
    t.d.compare_mode = GL_COMPARE_REF_TO_TEXTURE;
    t.d.compare_func = GL_LEQUAL;
    t.d.mag_filter = GL_LINEAR;
    t.bind();
    TextureUnit::Lookup l;
    l.s = 0.5f;  // halfway between the two texels
    l.t = 0.5f;
    l.explicit_lod = true;
    l.lod = -1;
    l.dref = 0.5f;  // 0.5 <= 0.25 fails, 0.5 <= 0.75 passes: the filtered result is 0.5
    EXPECT_NEAR(t.tu.lookup(0, l)[0], 0.5f, 1e-5);
    l.dref = 0.1f;
    EXPECT_NEAR(t.tu.lookup(0, l)[0], 1.0f, 1e-5);
}

TEST(Texture, AnisotropicProbesAlongTheMajorAxis) {
    Tex t(AnisoFilter::Probes);
    t.make(64, 64, 7, grey);
    t.d.min_filter = GL_LINEAR_MIPMAP_LINEAR;
    t.d.mag_filter = GL_LINEAR;
    t.d.max_anisotropy = 16;
    t.bind();
    TextureUnit::Lookup l;
    l.s = l.t = 0.5f;
    l.have_derivatives = true;
    // A footprint 8 texels long in x and 1 in y: N = min(ceil(8 / 1), 16) = 8 probes.
    l.dsdx = 8.0f / 64;
    l.dtdy = 1.0f / 64;
    t.tu.reset_counters();
    FilterMode m;
    t.tu.lookup(0, l, &m);
    EXPECT_EQ(m, FilterMode::Anisotropic);
    EXPECT_EQ(t.tu.counters().probes[size_t(FilterMode::Anisotropic)], 8u);
    // lambda = log2(8 / 8) = 0 magnifies: each probe is bilinear, 4 texels.
    EXPECT_EQ(t.tu.counters().texels[size_t(FilterMode::Anisotropic)], 8u * 4);
    // With a maximum of 4 the count is capped.
    t.d.max_anisotropy = 4;
    t.bind();
    t.tu.reset_counters();
    t.tu.lookup(0, l, &m);
    EXPECT_EQ(t.tu.counters().probes[size_t(FilterMode::Anisotropic)], 4u);
    // An isotropic footprint takes one probe and is plain trilinear.
    l.dtdy = 8.0f / 64;
    t.tu.reset_counters();
    t.tu.lookup(0, l, &m);
    EXPECT_EQ(m, FilterMode::Trilinear);
    EXPECT_EQ(t.tu.counters().probes[size_t(FilterMode::Trilinear)], 1u);
}

// Heckbert's EWA (1989, §3.5.8), as Mesa's softpipe and llvmpipe filter
// anisotropic lookups: with derivatives (ux, vx) and (uy, vy) in texels of
// the chosen level, A = vx^2 + vy^2 + 1, B = -2 (ux vx + uy vy),
// C = ux^2 + uy^2 + 1 and F = A C - B^2 / 4, the texels with
// A u^2 + B u v + C v^2 < F (u, v: offsets from the sample point) are
// averaged with Gaussian weights.
TEST(Texture, EwaAveragesTheTexelsInsideTheFootprintEllipse) {
    Tex t;
    // A ramp linear in x and y: texel (x, y) = (x + y) / 255.
    t.make(64, 64, 7, [](uint32_t, uint32_t x, uint32_t y) {
        const float v = float(x + y) / 255.0f;
        return RGBA{v, v, v, 1.0f};
    });
    t.d.min_filter = GL_LINEAR_MIPMAP_LINEAR;
    t.d.mag_filter = GL_LINEAR;
    t.d.max_anisotropy = 16;
    t.bind();
    TextureUnit::Lookup l;
    l.s = l.t = 0.5f;  // texel-centre offsets +-0.5, +-1.5, ... from (31.5, 31.5)
    l.have_derivatives = true;
    FilterMode m;
    // A one-texel isotropic footprint: level 0 (log2 1), A = C = 2, F = 4, so
    // u^2 + v^2 < 2 holds for the four texels at (+-0.5, +-0.5) only.
    l.dsdx = l.dtdy = 1.0f / 64;
    t.tu.reset_counters();
    RGBA c = t.tu.lookup(0, l, &m);
    EXPECT_EQ(m, FilterMode::Anisotropic);
    EXPECT_EQ(t.tu.counters().texels[size_t(FilterMode::Anisotropic)], 4u);
    // Equal weights on a footprint symmetric about the sample point: the
    // ramp is linear in x and y, so the average is its value there.
    EXPECT_NEAR(c[0], 63.0f / 255.0f, 1e-5);
    // 8 texels long in x: A = 2, C = 65, F = 130; rows v = +-0.5 keep
    // u^2 < (130 - 65 / 4) / 2 = 56.9, |u| <= 7.5: 16 texels each; rows
    // v = +-1.5 have 65 * 2.25 > 130. The minor axis (1 texel) picks level 0.
    l.dsdx = 8.0f / 64;
    t.tu.reset_counters();
    c = t.tu.lookup(0, l, &m);
    EXPECT_EQ(t.tu.counters().texels[size_t(FilterMode::Anisotropic)], 32u);
    EXPECT_NEAR(c[0], 63.0f / 255.0f, 1e-5);
    // A maximum anisotropy of 4 lengthens the minor axis to 8 / 4 = 2: level
    // 1 (32 x 32), where the footprint is (4, 0.5) texels: A = 1.25, C = 17,
    // F = 21.25; rows v = +-0.5 keep u^2 < 17 (1 - 0.2) = 13.6, |u| <= 3.5:
    // 8 texels each, 16 in all.
    t.d.max_anisotropy = 4;
    t.bind();
    t.tu.reset_counters();
    t.tu.lookup(0, l, &m);
    EXPECT_EQ(t.tu.counters().texels[size_t(FilterMode::Anisotropic)], 16u);
}

TEST(Texture, EwaKeepsAUniformTextureUniformAndBoundsItsWork) {
    Tex t;
    t.make(64, 64, 7, [](uint32_t, uint32_t, uint32_t) {
        return RGBA{64 / 255.0f, 128 / 255.0f, 192 / 255.0f, 1.0f};
    });
    t.d.min_filter = GL_LINEAR_MIPMAP_LINEAR;
    t.d.mag_filter = GL_LINEAR;
    t.d.wrap_s = t.d.wrap_t = GL_REPEAT;
    t.d.max_anisotropy = 16;
    t.bind();
    TextureUnit::Lookup l;
    l.s = 0.3f;
    l.t = 0.7f;
    l.have_derivatives = true;
    l.dsdx = 5.0f / 64;
    l.dtdx = 2.0f / 64;
    l.dsdy = -1.0f / 64;
    l.dtdy = 3.0f / 64;
    RGBA c = t.tu.lookup(0, l);
    for (size_t k = 0; k < 4; ++k)
        EXPECT_NEAR(c[k], (RGBA{64 / 255.0f, 128 / 255.0f, 192 / 255.0f, 1.0f})[k], 1e-6);
    // MAX_LOD 0 with a footprint a million texels long: the ellipse is not
    // scanned, one bilinear probe answers.
    t.d.max_lod = 0;
    t.bind();
    l.dsdx = 1e6f;
    t.tu.reset_counters();
    c = t.tu.lookup(0, l);
    EXPECT_EQ(t.tu.counters().texels[size_t(FilterMode::Anisotropic)], 4u);
    EXPECT_NEAR(c[1], 128 / 255.0f, 1e-6);
    // Non-finite derivatives give a finite colour.
    l.dsdx = std::nanf("");
    c = t.tu.lookup(0, l);
    EXPECT_TRUE(std::isfinite(c[0]) && std::isfinite(c[3]));
}

TEST(Texture, FormatsDecodeToRgba) {
    uint8_t p[16] = {};
    encode(gcs::Format::RGB565, {1.0f, 0.5f, 0.0f, 1.0f}, p);
    RGBA c = decode(gcs::Format::RGB565, p);
    EXPECT_FLOAT_EQ(c[0], 1.0f);
    EXPECT_NEAR(c[1], 32.0f / 63.0f, 1e-6);  // round(0.5 * 63) = 32
    EXPECT_FLOAT_EQ(c[3], 1.0f);
    p[0] = 200;
    c = decode(gcs::Format::L8, p);
    EXPECT_FLOAT_EQ(c[0], 200.0f / 255.0f);
    EXPECT_FLOAT_EQ(c[2], 200.0f / 255.0f);
    EXPECT_FLOAT_EQ(c[3], 1.0f);
    c = decode(gcs::Format::A8, p);
    EXPECT_FLOAT_EQ(c[0], 0.0f);
    EXPECT_FLOAT_EQ(c[3], 200.0f / 255.0f);
    encode(gcs::Format::RGBA4, {0.0f, 1.0f, 0.5f, 0.2f}, p);
    c = decode(gcs::Format::RGBA4, p);
    EXPECT_NEAR(c[2], 8.0f / 15.0f, 1e-6);  // round(7.5) = 8
    EXPECT_NEAR(c[3], 3.0f / 15.0f, 1e-6);
    encode(gcs::Format::RGB5A1, {0.0f, 1.0f, 0.0f, 0.6f}, p);
    c = decode(gcs::Format::RGB5A1, p);
    EXPECT_FLOAT_EQ(c[1], 1.0f);
    EXPECT_FLOAT_EQ(c[3], 1.0f);
    encode(gcs::Format::RGBA16F, {1.5f, -2.0f, 65504.0f, 0.1f}, p);
    c = decode(gcs::Format::RGBA16F, p);
    EXPECT_FLOAT_EQ(c[0], 1.5f);
    EXPECT_FLOAT_EQ(c[2], 65504.0f);
    EXPECT_NEAR(c[3], 0.1f, 1e-4);
}

TEST(Texture, IncompleteTexturesSampleBlackOpaque) {
    Tex t;
    t.make(4, 4, 1, grey);
    t.d.complete = false;
    RGBA c = t.at(0.5f, 0.5f);
    EXPECT_EQ(c, (RGBA{0, 0, 0, 1}));
}

// GL 4.6 §8.14.2: "the texel offsets (δu, δv, δw) ... are added to the u, v
// and w texel coordinates" (u = s w_t + δu) of each level looked up, so an
// offset moves by whole texels of that level, and wraps like any coordinate.
TEST(Texture, TextureOffsetMovesByTexelsOfTheLevel) {
    Tex t;
    t.make(8, 8, 2, [](uint32_t l, uint32_t x, uint32_t y) {
        const float v = float(l * 100 + x * 10 + y) / 255.0f;
        return RGBA{v, v, v, 1.0f};
    });
    t.d.wrap_s = t.d.wrap_t = GL_REPEAT;
    t.bind();
    auto at = [&](float s, float tt, float lod, int du, int dv) {
        TextureUnit::Lookup l;
        l.s = s;
        l.t = tt;
        l.lod = lod;
        l.explicit_lod = true;
        l.du = du;
        l.dv = dv;
        return t.tu.lookup(0, l)[0] * 255.0f;
    };
    // Level 0: s = 0.3 -> u = 2.4 -> texel 2; offset (2, -1) -> texel (4, 4) from (2, 5).
    EXPECT_NEAR(at(0.3f, 0.7f, 0, 0, 0), 25, 1e-3);
    EXPECT_NEAR(at(0.3f, 0.7f, 0, 2, -1), 44, 1e-3);
    // Level 1 (4x4): u = 1.2 -> texel 1; the same offset is two texels of level 1.
    t.d.min_filter = GL_NEAREST_MIPMAP_NEAREST;
    t.bind();
    EXPECT_NEAR(at(0.3f, 0.7f, 1, 2, -1), 100 + 30 + 1, 1e-3);
    // Off the edge it wraps (GL_REPEAT): texel 7 + 3 = 10 -> 2.
    EXPECT_NEAR(at(7.5f / 8, 0.5f / 8, 0, 3, 0), 20, 1e-3);
}

// texelFetchOffset: GL 4.6 §11.1.3.2, the offset is added to the integer
// coordinates before the texel is read; out of range reads 0.
TEST(Texture, TexelFetchOffsetAddsToTheIntegerCoordinates) {
    Tex t;
    t.make(8, 8, 1, grey);
    t.bind();
    isa::TexOperands op;
    op.lod = isa::TexOperands::Fetch;
    op.offset[0] = 3;
    op.offset[1] = -2;
    const int32_t x[2] = {1, 6}, y[2] = {4, 4}, lvl[2] = {0, 0};
    float X[2], Y[2], L[2];
    for (int i = 0; i < 2; ++i) {
        X[i] = std::bit_cast<float>(x[i]);
        Y[i] = std::bit_cast<float>(y[i]);
        L[i] = std::bit_cast<float>(lvl[i]);
    }
    isa::TextureSampler::Request r;
    r.op = &op;
    r.width = 2;
    r.mask = 3;
    r.coord[0] = X;
    r.coord[1] = Y;
    r.extra[0] = L;
    r.num_coords = 2;
    r.num_extra = 1;
    float o[4][2];
    float* const out[4] = {o[0], o[1], o[2], o[3]};
    t.tu.sample(r, out);
    EXPECT_FLOAT_EQ(o[0][0], (4 * 16 + 2) / 255.0f);  // (1 + 3, 4 - 2)
    EXPECT_FLOAT_EQ(o[0][1], 0.0f);                   // (9, 2): outside the level
}

namespace {

// Image k of a layered texture: every texel (k + 1) * 20 / 255 in red.
RGBA per_image(uint32_t k, uint32_t, uint32_t) {
    return {float((k + 1) * 20) / 255.0f, 0.0f, 0.0f, 1.0f};
}

}  // namespace

// GL 4.6 §8.14.2: for an array texture "layer = max(0, min(d - 1,
// floor(r + 0.5)))"; the layer coordinate is neither wrapped nor filtered.
TEST(Texture, AnArrayLayerIsTheThirdCoordinateRoundedAndClamped) {
    Tex t;
    t.make_layered(gcs::TextureType::Tex2DArray, 4, 4, 3, per_image);
    t.d.min_filter = t.d.mag_filter = GL_LINEAR;
    t.bind();
    auto layer_at = [&](float r) {
        TextureUnit::Lookup l;
        l.s = 0.5f;
        l.t = 0.5f;
        l.layer = r;
        l.explicit_lod = true;
        return t.tu.lookup(0, l)[0] * 255.0f / 20.0f - 1.0f;
    };
    EXPECT_FLOAT_EQ(layer_at(0.0f), 0.0f);
    EXPECT_FLOAT_EQ(layer_at(0.49f), 0.0f);
    EXPECT_FLOAT_EQ(layer_at(0.5f), 1.0f);
    EXPECT_FLOAT_EQ(layer_at(1.7f), 2.0f);
    EXPECT_FLOAT_EQ(layer_at(9.0f), 2.0f);   // clamped to d - 1
    EXPECT_FLOAT_EQ(layer_at(-3.0f), 0.0f);  // and to 0
}

// GL 4.6 §8.14.2: a 3D texture's w = r * depth; GL_NEAREST takes slice
// floor(w) under the R wrap mode, GL_LINEAR blends slices k0 = floor(w - 1/2)
// and k0 + 1 by the fraction of w - 1/2.
TEST(Texture, A3DTextureFiltersBetweenTheTwoSlicesAboutR) {
    Tex t;
    t.make_layered(gcs::TextureType::Tex3D, 2, 2, 4, per_image);
    t.bind();
    auto red = [&](float r) {
        TextureUnit::Lookup l;
        l.s = 0.25f;
        l.t = 0.25f;
        l.r = r;
        l.explicit_lod = true;
        return t.tu.lookup(0, l)[0] * 255.0f;
    };
    EXPECT_NEAR(red(0.3f), 40.0f, 1e-3f);  // w = 1.2: slice 1
    t.d.wrap_r = GL_REPEAT;
    t.bind();
    EXPECT_NEAR(red(1.1f), 20.0f, 1e-3f);  // w = 4.4: slice 4, repeated to 0
    t.d.wrap_r = GL_CLAMP_TO_EDGE;
    t.d.min_filter = t.d.mag_filter = GL_LINEAR;
    t.bind();
    // w = 2.0: w - 1/2 = 1.5, slices 1 and 2 half each: (40 + 60) / 2.
    EXPECT_NEAR(red(0.5f), 50.0f, 1e-3f);
    // w = 1.75: slices 1 and 2 at 1/4: 40 + 20 / 4.
    EXPECT_NEAR(red(0.4375f), 45.0f, 1e-3f);
    // GL_CLAMP_TO_BORDER past the last slice blends in the border colour.
    t.d.wrap_r = GL_CLAMP_TO_BORDER;
    t.d.border = {1.0f, 0.0f, 0.0f, 1.0f};
    t.bind();
    EXPECT_NEAR(red(1.0f), (80.0f + 255.0f) / 2.0f, 1e-3f);  // w = 4: slices 3 and 4 (border)
}

// ARB_texture_rectangle: the coordinates are texel coordinates, "(s, t)
// ... not normalized" (u = s, v = t in GL 4.6 §8.14.2's terms).
TEST(Texture, ARectangleTextureTakesCoordinatesInTexels) {
    Tex t;
    t.make(8, 4, 1, grey);
    t.d.unnormalized = true;
    t.bind();
    auto at = [&](float s, float tt) {
        TextureUnit::Lookup l;
        l.s = s;
        l.t = tt;
        l.explicit_lod = true;
        return t.tu.lookup(0, l)[0];
    };
    EXPECT_FLOAT_EQ(at(2.5f, 1.5f), grey(0, 2, 1)[0]);
    EXPECT_FLOAT_EQ(at(7.9f, 3.9f), grey(0, 7, 3)[0]);
    t.d.min_filter = t.d.mag_filter = GL_LINEAR;
    t.bind();
    // (2.0, 1.5): texels x = 1 and 2 of row 1, half each.
    EXPECT_NEAR(at(2.0f, 1.5f), (grey(0, 1, 1)[0] + grey(0, 2, 1)[0]) / 2.0f, 1e-6f);
}

// A cube map array's layer picks the cube, the direction its face (Table
// 8.19): layer-face 6 layer + face.
TEST(Texture, ACubeMapArrayPicksTheCubeThenTheFace) {
    Tex t;
    t.make_layered(gcs::TextureType::CubeArray, 2, 2, 12, per_image);
    t.bind();
    auto image = [&](float x, float y, float z, float layer) {
        TextureUnit::Lookup l;
        l.s = x;
        l.t = y;
        l.r = z;
        l.layer = layer;
        l.explicit_lod = true;
        return std::lround(t.tu.lookup(0, l)[0] * 255.0f / 20.0f) - 1;
    };
    EXPECT_EQ(image(1, 0.1f, 0.1f, 0), 0);    // +X of cube 0
    EXPECT_EQ(image(0.1f, -1, 0.1f, 1), 9);   // -Y of cube 1: 6 + 3
    EXPECT_EQ(image(0.1f, 0.1f, -1, 1), 11);  // -Z of cube 1
}

// textureSize of a layered texture: a 3D level's depth halves, an array's
// layers stay (GLSL 4.60 §8.9.1), a cube map array counts cubes.
TEST(Texture, SizeQueriesAnswerTheDepthOrTheLayers) {
    Tex t;
    t.make_layered(gcs::TextureType::Tex2DArray, 4, 2, 5, per_image);
    t.bind();
    uint32_t s[3];
    t.tu.size(0, 0, s);
    EXPECT_EQ(s[0], 4u);
    EXPECT_EQ(s[1], 2u);
    EXPECT_EQ(s[2], 5u);
    t.make_layered(gcs::TextureType::CubeArray, 2, 2, 12, per_image);
    t.bind();
    t.tu.size(0, 0, s);
    EXPECT_EQ(s[2], 2u);
    t.make(4, 4, 1, grey);
    t.bind();
    t.tu.size(0, 0, s);
    EXPECT_EQ(s[2], 1u);
}

// GLSL 4.60 §8.9.1 textureQueryLevels: "the number of mipmap levels
// accessible in the texture": from the base level to q = min(the last
// level, max(base, MAX_LEVEL)) (GL 4.6 §8.14.3); 0 for an incomplete one.
TEST(Texture, QueryLevelsCountsTheLevelsFromBaseToQ) {
    Tex t;
    t.make(16, 16, 5, grey);
    t.bind();
    EXPECT_EQ(t.tu.levels(0), 5u);
    t.d.base_level = 1;
    t.bind();
    EXPECT_EQ(t.tu.levels(0), 4u);
    t.d.base_level = 0;
    t.d.max_level = 2;
    t.bind();
    EXPECT_EQ(t.tu.levels(0), 3u);
    t.d.complete = false;
    t.bind();
    EXPECT_EQ(t.tu.levels(0), 0u);
}

// ARB_texture_query_lod: y is lambda (log2 of the scale factor, biased);
// x the level accessed: 0 without mipmaps, "ceil(lambda + 0.5) - 1" for
// *_MIPMAP_NEAREST, lambda itself (the blend between two) for
// *_MIPMAP_LINEAR, each clamped to the levels there are.
TEST(Texture, QueryLodAnswersTheLevelAndLambda) {
    Tex t;
    t.make(16, 16, 5, grey);
    auto query = [&](float texels_per_pixel) {
        t.bind();
        TextureUnit::Lookup l;
        l.s = l.t = 0.5f;
        l.dsdx = texels_per_pixel / 16.0f;
        l.dtdy = texels_per_pixel / 16.0f;
        l.have_derivatives = true;
        return t.tu.query_lod(0, l);
    };
    auto q = query(4.0f);  // lambda 2
    EXPECT_FLOAT_EQ(q[1], 2.0f);
    EXPECT_FLOAT_EQ(q[0], 0.0f);  // GL_NEAREST: no mipmaps
    t.d.min_filter = GL_NEAREST_MIPMAP_NEAREST;
    q = query(std::exp2(1.5f));  // lambda 1.5: level ceil(2) - 1 = 1
    EXPECT_FLOAT_EQ(q[1], 1.5f);
    EXPECT_FLOAT_EQ(q[0], 1.0f);
    t.d.min_filter = GL_LINEAR_MIPMAP_LINEAR;
    q = query(std::exp2(1.25f));
    EXPECT_FLOAT_EQ(q[0], 1.25f);
    t.d.lod_bias = 1.0f;  // the texture's bias moves both
    q = query(std::exp2(1.25f));
    EXPECT_FLOAT_EQ(q[1], 2.25f);
    EXPECT_FLOAT_EQ(q[0], 2.25f);
    q = query(1024.0f);  // lambda 11: level 4, the last there is
    EXPECT_FLOAT_EQ(q[1], 11.0f);
    EXPECT_FLOAT_EQ(q[0], 4.0f);
}

// GL 4.6 §8.14.2, texel gathering: "the four texels ... i0j1, i1j1, i1j0 and
// i0j0" of a linear filter's footprint at the base level, the selected
// component of each (after the swizzle), whatever the filters and LOD;
// textureGatherOffsets takes each texel from its own offset's footprint.
TEST(Texture, GatherReturnsTheFootprintsFourTexelsInGlOrder) {
    Tex t;
    // Level 0: red x * 16 + y, green 255 - that; level 1 differs (base only).
    t.make(8, 8, 2, [](uint32_t l, uint32_t x, uint32_t y) {
        const float v = float(x * 16 + y + l * 100) / 255.0f;
        return RGBA{v, 1.0f - v, 0.0f, 1.0f};
    });
    t.d.min_filter = GL_NEAREST_MIPMAP_NEAREST;
    t.d.mag_filter = GL_NEAREST;
    t.bind();
    isa::TexOperands op;
    op.query = isa::TexOperands::Gather;
    TextureUnit::Lookup l;
    l.s = 2.5f / 8.0f;  // u - 1/2 = 2: i0 = 2; v - 1/2 = 4.5: j0 = 4
    l.t = 5.0f / 8.0f;
    auto red = [](uint32_t x, uint32_t y) { return float(x * 16 + y) / 255.0f; };
    RGBA g = t.tu.gather(0, l, op);
    EXPECT_FLOAT_EQ(g[0], red(2, 5));  // i0j1
    EXPECT_FLOAT_EQ(g[1], red(3, 5));  // i1j1
    EXPECT_FLOAT_EQ(g[2], red(3, 4));  // i1j0
    EXPECT_FLOAT_EQ(g[3], red(2, 4));  // i0j0
    op.component = 1;                  // green
    g = t.tu.gather(0, l, op);
    EXPECT_FLOAT_EQ(g[3], 1.0f - red(2, 4));
    // The swizzle applies first: red read as alpha (1).
    t.d.swizzle = {3, 1, 2, 3};
    t.bind();
    op.component = 0;
    EXPECT_FLOAT_EQ(t.tu.gather(0, l, op)[0], 1.0f);
    t.d.swizzle = {0, 1, 2, 3};
    t.bind();
    // Per-texel offsets: texel k's footprint moved by offsets4[k].
    op.gather_offsets = true;
    op.offsets4 = {{{1, 0}, {0, 0}, {0, -1}, {-2, 2}}};
    g = t.tu.gather(0, l, op);
    EXPECT_FLOAT_EQ(g[0], red(3, 5));  // i0j1 of (i0 + 1, j0)
    EXPECT_FLOAT_EQ(g[1], red(3, 5));
    EXPECT_FLOAT_EQ(g[2], red(3, 3));  // i1j0 of (i0, j0 - 1)
    EXPECT_FLOAT_EQ(g[3], red(0, 6));  // i0j0 of (i0 - 2, j0 + 2)
}
