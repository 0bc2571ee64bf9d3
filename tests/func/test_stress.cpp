// The stability suite (issue 8): scenes built where clipping and
// rasterization break down. Their frames match Mesa (test_frames.cpp); here,
// the counters must show the failure each case provokes being handled, and
// no case may crash, hang or colour a pixel with NaN, on any committed
// capture.

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "app/frames.hpp"
#include "app/simulation.hpp"
#include "support/paths.hpp"

using namespace gpusim;

namespace {

struct Collect final : func::FrameSink {
    std::vector<func::Image> frames;
    void frame(uint32_t, func::Image img) override { frames.push_back(std::move(img)); }
};

// A committed capture at the functional level, as `gpusim run` runs it.
std::unique_ptr<app::Simulation> functional_run(const std::string& trace, func::FrameSink* frames) {
    app::SimulationOptions o;
    o.trace = trace;
    config::set(o.config, "sim.fidelity=functional");
    o.frame_sink = frames;
    auto sim = std::make_unique<app::Simulation>(std::move(o));
    sim->run();
    return sim;
}

struct Replay {
    Collect frames;
    std::unique_ptr<app::Simulation> sim;
    explicit Replay(const std::string& name) {
        for (const auto& e : test::committed_traces())
            if (e.name == name) {
                sim = functional_run(e.trace.string(), &frames);
                return;
            }
        ADD_FAILURE() << name << " is not in traces/manifest.tsv";
    }
    const func::Counters& frame(size_t i) const { return sim->functional().frames().at(i).totals; }
};

// Pixels of a frame by value of their red channel.
std::map<int, size_t> histogram(const func::Image& img) {
    std::map<int, size_t> h;
    for (size_t i = 0; i < img.rgb.size(); i += 3) ++h[img.rgb[i]];
    return h;
}

}  // namespace

TEST(RasterStress, NearPlaneTrianglesAreClippedNotDropped) {
    Replay r("raster-stress");
    ASSERT_EQ(r.frames.frames.size(), 5u);
    // Frame 1: twelve triangles, each with a vertex behind the eye (w < 0):
    // every one must be clipped against the near plane, none rejected whole.
    const auto& c = r.frame(1);
    EXPECT_EQ(c.c_invocations, 12u);
    EXPECT_EQ(c.c_clipped, 12u);
    EXPECT_EQ(c.c_rejected, 0u);
    EXPECT_GT(c.c_primitives, c.c_invocations) << "clipping turns each into a fan of more than one";
    EXPECT_GT(c.rs_pixels, 0u);
    EXPECT_EQ(c.ps_nan_colors, 0u);
}

TEST(RasterStress, TrianglesFarBeyondTheGuardBandAreClippedToIt) {
    Replay r("raster-stress");
    // Frame 2: eight wedges with vertices 1e3..1e6 viewports away, far
    // outside the guard band: each is clipped, and together they light most
    // of the window (their apexes differ, so neighbours overlap a little or
    // leave a crack).
    const auto& c = r.frame(2);
    EXPECT_EQ(c.c_invocations, 8u);
    EXPECT_EQ(c.c_clipped, 8u);
    const auto& img = r.frames.frames.at(2);
    EXPECT_GT(c.rs_pixels, uint64_t(img.width) * img.height * 9 / 10);
    EXPECT_EQ(c.ps_nan_colors, 0u);
}

TEST(RasterStress, SliversAndADenseMeshCoverEveryPixelExactlyOnce) {
    Replay r("raster-stress");
    // Frame 3: 600 slivers meeting at a point, blended additively at 1/4
    // grey. The top-left rule lights no pixel twice (none is 128) and leaves
    // none inside the fan dark; the fan's radius (1.5) stops just short of
    // the window's top-left corner (1.52 away), where two pixels stay dark,
    // in llvmpipe's frame as in ours (the frames are identical). The counters
    // agree with the image.
    const auto& sl = r.frames.frames.at(3);
    const auto hs = histogram(sl);
    EXPECT_FALSE(hs.count(128)) << "a pixel lit twice";
    for (const auto& [value, n] : hs)
        EXPECT_TRUE(value == 0 || value == 64) << n << " pixels of " << value;
    ASSERT_TRUE(hs.count(0));
    EXPECT_EQ(hs.at(0), 2u);
    EXPECT_EQ(sl.rgb[0], 0) << "the top-left pixel (rows top to bottom), outside the fan";
    EXPECT_EQ(sl.rgb[3], 0);
    EXPECT_EQ(r.frame(3).rs_pixels, hs.at(64));
    EXPECT_EQ(r.frame(3).c_invocations, 600u);
    // Frame 4: the jittered 96 x 72 grid: covered pixels are all 64 and there
    // are as many as the rasterizer says it covered.
    const auto& mesh = r.frames.frames.at(4);
    const auto hm = histogram(mesh);
    for (const auto& [value, n] : hm)
        EXPECT_TRUE(value == 0 || value == 64) << n << " pixels of " << value;
    ASSERT_TRUE(hm.count(64));
    EXPECT_EQ(r.frame(4).rs_pixels, hm.at(64))
        << "each covered pixel lit once: watertight, no overlap";
    EXPECT_EQ(r.frame(4).c_invocations, 96u * 72u * 2u);
}

// "The simulator never crashes, hangs or produces NaN colours, whatever the
// input": over every committed capture, the functional core colours no
// covered pixel with NaN.
class NoNanColours : public ::testing::TestWithParam<test::ManifestEntry> {};

TEST_P(NoNanColours, InAnyFrame) {
    const auto sim = functional_run(GetParam().trace.string(), nullptr);
    EXPECT_EQ(sim->functional().totals().ps_nan_colors, 0u);
    EXPECT_EQ(sim->functional().frames().size(), size_t(GetParam().frames));
}

INSTANTIATE_TEST_SUITE_P(Committed, NoNanColours, ::testing::ValuesIn(test::committed_traces()),
                         [](const auto& info) { return test::test_name(info.param.name); });

namespace {

// Red pixels (the farther wall showing through the nearer one) of a frame.
size_t red_pixels(const func::Image& img) {
    size_t n = 0;
    for (size_t i = 0; i < img.rgb.size(); i += 3) n += img.rgb[i] > 180 && img.rgb[i + 1] < 80;
    return n;
}

}  // namespace

// The depth-precision scene (traces/scenes/depth_precision.cpp): walls in
// pairs 0.1 units apart at 50 to 3200 units, the farther (red) one drawn
// first. A standard 24-bit (or 32-bit float) depth buffer ties the far
// pairs, and the ROP counts the ties; reverse Z ties nothing; 3e6 units from
// the origin float positions collapse every pair, camera-relative ones none.
TEST(DepthPrecision, StandardDepthFightsAndReverseZDoesNot) {
    auto frame2 = [](const std::string& name) {
        Replay r(name);
        EXPECT_EQ(r.frames.frames.size(), 4u) << name;
        return std::make_pair(r.frame(2), red_pixels(r.frames.frames.at(2)));
    };
    for (const std::string mode : {"depth-standard", "depth-standard32f"}) {
        const auto [c, red] = frame2(mode);
        EXPECT_EQ(red, 1024u) << mode << ": the 3200-unit pair fights over its whole 32 x 32 wall";
        EXPECT_GT(c.depth_ties, 0u) << mode;
        EXPECT_EQ(c.ps_nan_colors, 0u);
    }
    for (const std::string mode : {"depth-reverse", "depth-far-relative"}) {
        const auto [c, red] = frame2(mode);
        EXPECT_EQ(red, 0u) << mode;
        EXPECT_EQ(c.depth_ties, 0u) << mode;
        EXPECT_EQ(c.depth_fail, 0u) << mode << ": every nearer wall wins every pixel";
    }
    const auto [c, red] = frame2("depth-far-absolute");
    EXPECT_GT(red, 4u * 1000u) << "all four pairs collapse";
    EXPECT_GT(c.depth_ties, 0u);
}

// The shadow-map scene (traces/scenes/shadow_maps.cpp): without bias the lit
// ground shadows itself (acne), and the texture unit's comparisons show it:
// about half fail against the map's copy of the same surface; slope-scaled
// bias makes almost all of them pass; a 3x3 PCF compares nine times as much
// over the same pixels.
TEST(ShadowMaps, AcneWithoutBiasShowsInTheComparisons) {
    auto frame2 = [](const std::string& name) {
        Replay r(name);
        EXPECT_EQ(r.frames.frames.size(), 4u) << name;
        return r.frame(2);
    };
    const auto nobias = frame2("shadow-nobias"), bias = frame2("shadow-bias"),
               pcf = frame2("shadow-pcf3");
    ASSERT_GT(nobias.tex_shadow_compares, 0u);
    const double fail_nobias =
        1.0 - double(nobias.tex_shadow_passes) / double(nobias.tex_shadow_compares);
    const double fail_bias =
        1.0 - double(bias.tex_shadow_passes) / double(bias.tex_shadow_compares);
    EXPECT_GT(fail_nobias, 0.3) << "acne: the lit ground fails against itself";
    EXPECT_LT(fail_bias, 0.15) << "bias: only real shadow fails";
    EXPECT_EQ(bias.tex_shadow_compares, nobias.tex_shadow_compares)
        << "the same lookups, four texels each";
    EXPECT_EQ(pcf.tex_shadow_compares, 9 * bias.tex_shadow_compares);
    EXPECT_EQ(nobias.ps_nan_colors + bias.ps_nan_colors + pcf.ps_nan_colors, 0u);
}

// The antialiasing scene (traces/scenes/antialiasing.cpp): what each method
// pays shows in the counters. 4x MSAA shades each covered pixel once (a few
// more pixels than without it: those its edge samples reach) but tests depth
// and writes colour per sample; SSAA at 2x2 the resolution shades every
// sample; MSAA with a deferred G-buffer writes every sample's G-buffer
// texels and lights every sample. softpipe draws these captures without
// multisampling, so the envelope rule of test_frames.cpp would accept frames
// without antialiasing: here the multisampled frames must be within 40 dB
// of llvmpipe's, and far from the unantialiased ones.
TEST(Antialiasing, MsaaShadesOncePerPixelAndStoresEverySample) {
    const Replay none("antialiasing-none"), msaa("antialiasing-msaa4"), ssaa("antialiasing-ssaa4");
    const Replay def("antialiasing-deferred"), mdef("antialiasing-msaa4-deferred");
    auto ratio = [](uint64_t a, uint64_t b) { return double(a) / double(b); };
    for (size_t f = 1; f < 4; ++f) {
        const auto &n = none.frame(f), &m = msaa.frame(f), &s = ssaa.frame(f);
        EXPECT_GE(ratio(m.ps_invocations, n.ps_invocations), 1.0) << f;
        EXPECT_LT(ratio(m.ps_invocations, n.ps_invocations), 1.3) << f;
        EXPECT_GT(ratio(s.ps_invocations, n.ps_invocations), 3.8) << f;
        EXPECT_LT(ratio(s.ps_invocations, n.ps_invocations), 4.2) << f;
        EXPECT_GT(ratio(m.pixels_written, n.pixels_written), 3.8) << f;
        EXPECT_LT(ratio(m.pixels_written, n.pixels_written), 4.2) << f;
        EXPECT_LE(m.rs_samples, 4 * m.rs_pixels) << f;
        EXPECT_GT(m.rs_samples, 3 * m.rs_pixels) << f;
        EXPECT_EQ(n.rs_samples, n.rs_pixels) << f;
        const auto &d = def.frame(f), &md = mdef.frame(f);
        EXPECT_GT(ratio(md.tex_nearest_lookups, d.tex_nearest_lookups), 3.9)
            << f << ": every sample's G-buffer read";
        EXPECT_GT(ratio(md.pixels_written, d.pixels_written), 3.0)
            << f << ": every sample's G-buffer written";
        EXPECT_GT(ratio(md.ps_lane_instructions, d.ps_lane_instructions), 3.0)
            << f << ": every sample lit";
        for (const auto* r : {&none, &msaa, &ssaa, &def, &mdef})
            EXPECT_EQ(r->frame(f).ps_nan_colors, 0u);
    }
    for (const auto& [name, r] :
         {std::pair{"antialiasing-msaa4", &msaa}, std::pair{"antialiasing-ssaa4", &ssaa},
          std::pair{"antialiasing-msaa4-deferred", &mdef}}) {
        const auto dir = test::source_dir() / "traces" / "scenes" / name / "llvmpipe";
        for (size_t f = 1; f < 4; ++f) {
            const func::Image lp = func::read_png((dir / app::frame_name(uint32_t(f))).string());
            EXPECT_GE(app::diff(r->frames.frames.at(f), lp).psnr, 40.0) << name << " frame " << f;
            EXPECT_LT(app::diff(r->frames.frames.at(f), none.frames.frames.at(f)).psnr, 36.0)
                << name << " frame " << f << " looks like the unantialiased one";
        }
    }
}

// The texture-filtering scene (traces/scenes/texture_filtering.cpp): a
// receding plane, where point sampling aliases and isotropic filters blur
// the distance. The texture unit's counters show what each filter read:
// nearest one texel a lookup, bilinear four, trilinear four to eight (two
// levels where minified), and the EWA filter of the anisotropic captures
// more the higher the maximum anisotropy (its footprint follows the minor
// axis down to 1/N of the major one).
TEST(TextureFiltering, EachFilterReadsItsFootprint) {
    auto per_lookup = [](const Replay& r, auto lookups, auto texels) {
        uint64_t l = 0, t = 0;
        for (size_t f = 1; f < 4; ++f) {
            l += r.frame(f).*lookups;
            t += r.frame(f).*texels;
        }
        EXPECT_GT(l, 0u);
        return double(t) / double(l);
    };
    using C = func::Counters;
    EXPECT_EQ(per_lookup(Replay("texture-filtering-nearest"), &C::tex_nearest_lookups,
                         &C::tex_nearest_texels),
              1.0);
    EXPECT_EQ(per_lookup(Replay("texture-filtering-bilinear"), &C::tex_bilinear_lookups,
                         &C::tex_bilinear_texels),
              4.0);
    const double tri = per_lookup(Replay("texture-filtering-trilinear"), &C::tex_trilinear_lookups,
                                  &C::tex_trilinear_texels);
    EXPECT_GT(tri, 4.0);
    EXPECT_LE(tri, 8.0);
    double last = tri / 2;
    for (const char* n : {"2", "4", "8", "16"}) {
        const Replay r(std::string("texture-filtering-aniso") + n);
        const double ewa = per_lookup(r, &C::tex_anisotropic_lookups, &C::tex_anisotropic_texels);
        EXPECT_GT(ewa, last) << n << "x";
        last = ewa;
        for (size_t f = 1; f < 4; ++f) EXPECT_EQ(r.frame(f).ps_nan_colors, 0u);
    }
}

namespace {

// How a replayed frame differs from a reference image: the channels that
// differ and the largest difference.
struct FrameDifference {
    size_t channels = 0;
    int worst = 0;
};
FrameDifference difference(const func::Image& ours, const std::filesystem::path& png) {
    const func::Image ref = func::read_png(png.string());
    EXPECT_EQ(ours.width, ref.width) << png;
    EXPECT_EQ(ours.height, ref.height) << png;
    FrameDifference d;
    if (ours.rgb.size() != ref.rgb.size()) return {ours.rgb.size(), 255};
    for (size_t k = 0; k < ours.rgb.size(); ++k) {
        const int e = std::abs(int(ours.rgb[k]) - int(ref.rgb[k]));
        d.worst = std::max(d.worst, e);
        d.channels += e != 0;
    }
    return d;
}

}  // namespace

TEST(Wireframe, EveryLineOutlineAndPointIsLlvmpipesPixelForPixel) {
    // The wireframe scene (traces/scenes/wireframe.cpp): outlines in polygon
    // mode GL_LINE with and without edge flags, lines in sixteen directions
    // from pixel centres and from between them, smooth-shaded loops and
    // strips, wide lines and legacy points, all through a glOrtho whose
    // scale float cannot hold, into the window (frames 1 and 3) and into a
    // framebuffer object (frame 2). Which pixels a line ends on depends on
    // the last bit of its window coordinates and on the setup space Mesa
    // chooses them in, so the frames must be llvmpipe's exactly, not only
    // within the 40 dB of test_frames.cpp.
    Replay r("wireframe");
    ASSERT_EQ(r.frames.frames.size(), 4u);
    const auto dir = test::source_dir() / "traces" / "scenes" / "wireframe" / "llvmpipe";
    for (size_t i = 1; i < 4; ++i) {
        EXPECT_EQ(difference(r.frames.frames[i], dir / app::frame_name(uint32_t(i))).channels, 0u)
            << "frame " << i;
        // Lines, outlines and points were drawn: the counters say so.
        EXPECT_GT(r.frame(i).rs_pixels, 1000u) << "frame " << i;
    }
}

TEST(Accumulation, EveryFrameIsMesasOwnRenderingWithinOneStep) {
    // The accumulation scene (traces/scenes/accumulation.cpp): glClearAccum
    // and scissored accumulation clears, GL_LOAD, GL_ACCUM, GL_MULT, GL_ADD,
    // and GL_RETURN whole, under a colour mask and inside a scissor box.
    // glretrace's windows have no accumulation buffer, so the reference is
    // the program's own frames on llvmpipe (live/). Mesa's accum.c keeps the
    // buffer as int16 and reads and writes the window's sRGB-capable colour
    // buffer through its sRGB format; its sRGB encoding is a table
    // approximation, so a channel may be one step off (as piglit's probes
    // allow), no more.
    Replay r("accumulation");
    ASSERT_EQ(r.frames.frames.size(), 4u);
    const auto dir = test::source_dir() / "traces" / "scenes" / "accumulation" / "live";
    for (size_t i = 0; i < 4; ++i) {
        const FrameDifference d =
            difference(r.frames.frames[i], dir / app::frame_name(uint32_t(i)));
        EXPECT_LE(d.worst, 1) << "frame " << i;
        EXPECT_LT(d.channels, r.frames.frames[i].rgb.size() / 50) << "frame " << i;
    }
}
