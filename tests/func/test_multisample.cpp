// Multisampling against OpenGL ES 3.2 §14.3.1: "each pixel fragment ... is
// considered to consist of [SAMPLES] sample points"; coverage is tested at
// each sample's location, depth and stencil are tested and stored per
// sample, and "the color value ... is written into each sample location that
// is covered and passes"; glBlitFramebuffer from a multisample buffer
// resolves it (§16.2.1), and texelFetch of a sampler2DMS reads one sample
// (§8.9, GLSL ES 3.10 §8.9.3). Sample positions are the standard 4x
// pattern llvmpipe uses: x offsets 6/16, 14/16, 2/16, 10/16 for samples 0-3.

#include <gtest/gtest.h>

#include <map>
#include <random>

#include "common/error.hpp"
#include "func/raster.hpp"
#include "support/gl_scene.hpp"

using namespace gpusim;
using namespace gpusim::func;

namespace {

WindowVertex wv(float x, float y) {
    return WindowVertex{x, y, 0.5f, 1.0f, 0};
}

// Which samples of which pixel a set of triangles covered, how often.
struct SampleCoverage {
    std::map<std::pair<int, int>, std::array<int, 8>> count;
    std::vector<RasterPrim> prims;
    std::vector<Quad> quads;
    Rasterizer r{8};
    explicit SampleCoverage(uint32_t samples, int w = 32, int h = 32) {
        r.set_bounds({0, 0, w, h});
        r.set_samples(samples);
    }
    void tri(WindowVertex a, WindowVertex b, WindowVertex c) {
        quads.clear();
        r.triangle({a, b, c}, true, 0, prims, quads);
        for (const Quad& q : quads)
            for (int p = 0; p < 4; ++p) {
                EXPECT_EQ((q.cover >> p & 1) != 0, q.smask[p] != 0);
                for (int s = 0; s < 8; ++s)
                    if (q.smask[p] >> s & 1) ++count[{q.x + (p & 1), q.y + (p >> 1)}][size_t(s)];
            }
    }
    uint8_t mask(int x, int y) const {
        auto it = count.find({x, y});
        uint8_t m = 0;
        if (it != count.end())
            for (int s = 0; s < 8; ++s) m |= uint8_t(it->second[size_t(s)] ? 1 << s : 0);
        return m;
    }
};

}  // namespace

TEST(Multisample, CoverageIsTestedAtEachSamplePosition) {
    SampleCoverage c(4);
    // Everything left of x = 10.5: in pixel 10 only samples 0 (x + 0.375)
    // and 2 (x + 0.125) are left of the edge.
    c.tri(wv(10.5f, -40), wv(10.5f, 40), wv(-60, 0));
    for (int y = 2; y < 8; ++y) {
        EXPECT_EQ(c.mask(9, y), 0xf) << y;
        EXPECT_EQ(c.mask(10, y), 0x5) << y;
        EXPECT_EQ(c.mask(11, y), 0) << y;
    }
    // A horizontal edge at y = 4.5: samples 0 (y + 0.125) and 1 (y + 0.375) lie below it.
    SampleCoverage h(4);
    h.tri(wv(-40, 4.5f), wv(-40, -60), wv(60, 4.5f));
    EXPECT_EQ(h.mask(3, 3), 0xf);
    EXPECT_EQ(h.mask(3, 4), 0x3);
    EXPECT_EQ(h.mask(3, 5), 0);
    EXPECT_EQ(h.r.stats().samples, 4 * h.r.stats().pixels - 2 * 32)
        << "row 4's 32 pixels have 2 samples each";
}

TEST(Multisample, SharedEdgesCoverEverySampleOnce) {
    // A jittered grid of quads split into triangles: every sample inside
    // the mesh is covered exactly once (§14.6.1's rule, per sample).
    for (uint32_t samples : {2u, 4u, 8u}) {
        SampleCoverage c(samples, 40, 40);
        std::mt19937 rng(7);
        std::uniform_real_distribution<float> jitter(-0.45f, 0.45f);
        float gx[7][7], gy[7][7];
        for (int j = 0; j < 7; ++j)
            for (int i = 0; i < 7; ++i) {
                const bool border = i == 0 || j == 0 || i == 6 || j == 6;
                gx[j][i] = 2.0f + 6.0f * float(i) + (border ? 0 : jitter(rng) * 4);
                gy[j][i] = 2.0f + 6.0f * float(j) + (border ? 0 : jitter(rng) * 4);
            }
        for (int j = 0; j < 6; ++j)
            for (int i = 0; i < 6; ++i) {
                const WindowVertex a = wv(gx[j][i], gy[j][i]), b = wv(gx[j][i + 1], gy[j][i + 1]);
                const WindowVertex d = wv(gx[j + 1][i], gy[j + 1][i]),
                                   e = wv(gx[j + 1][i + 1], gy[j + 1][i + 1]);
                c.tri(a, b, e);
                c.tri(a, e, d);
            }
        size_t inside = 0;
        for (int y = 3; y < 37; ++y)
            for (int x = 3; x < 37; ++x)
                for (uint32_t s = 0; s < samples; ++s) {
                    const int n = c.count[{x, y}][s];
                    EXPECT_EQ(n, 1) << samples << "x: pixel " << x << "," << y << " sample " << s;
                    ++inside;
                }
        EXPECT_EQ(inside, size_t(34 * 34) * samples);
    }
}

namespace {

constexpr uint32_t kRenderbuffer = 0x8D41, kReadFb = 0x8CA8, kDrawFb = 0x8CA9, kTex2DMs = 0x9100;

// A 16x16 window, a white-on-black vertical edge at x = 8.5 drawn into
// framebuffer 100 (colour renderbuffer 101, depth renderbuffer 102, `samples`
// each, `scale` times the window's size), then blitted into the float
// target (framebuffer 91) for reading.
struct EdgeScene {
    test::GlScene s{16, 16};
    uint32_t prog = 0;
    int size;
    explicit EdgeScene(int samples, int scale = 1, uint32_t color_format = GL_RGBA8)
        : size(16 * scale) {
        s.float_target();
        s.call("glGenRenderbuffers",
               {test::Calls::i(2), test::Calls::arr(test::Calls::u(101), test::Calls::u(102))});
        s.call("glBindRenderbuffer", {test::Calls::u(kRenderbuffer), test::Calls::u(101)});
        s.call("glRenderbufferStorageMultisample",
               {test::Calls::u(kRenderbuffer), test::Calls::i(samples),
                test::Calls::u(color_format), test::Calls::i(size), test::Calls::i(size)});
        s.call("glBindRenderbuffer", {test::Calls::u(kRenderbuffer), test::Calls::u(102)});
        s.call("glRenderbufferStorageMultisample",
               {test::Calls::u(kRenderbuffer), test::Calls::i(samples),
                test::Calls::u(GL_DEPTH_COMPONENT24), test::Calls::i(size), test::Calls::i(size)});
        s.call("glGenFramebuffers", {test::Calls::i(1), test::Calls::arr(test::Calls::u(100))});
        s.call("glBindFramebuffer", {test::Calls::u(GL_FRAMEBUFFER), test::Calls::u(100)});
        s.call("glFramebufferRenderbuffer",
               {test::Calls::u(GL_FRAMEBUFFER), test::Calls::u(GL_COLOR_ATTACHMENT0),
                test::Calls::u(kRenderbuffer), test::Calls::u(101)});
        s.call("glFramebufferRenderbuffer",
               {test::Calls::u(GL_FRAMEBUFFER), test::Calls::u(GL_DEPTH_ATTACHMENT),
                test::Calls::u(kRenderbuffer), test::Calls::u(102)});
        s.call("glViewport",
               {test::Calls::i(0), test::Calls::i(0), test::Calls::i(size), test::Calls::i(size)});
        s.call("glClearColor",
               {test::Calls::f(0), test::Calls::f(0), test::Calls::f(0), test::Calls::f(1)});
        s.call("glClear", {test::Calls::u(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT)});
        prog = s.program("attribute vec3 pos;\nvoid main() { gl_Position = vec4(pos, 1.0); }\n",
                         "precision mediump float;\nuniform vec4 color;\nvoid main() { "
                         "gl_FragColor = color; }\n",
                         {{"pos", 0}});
    }
    // A triangle left (or right) of window x = 8.5 at depth z (NDC), colour c.
    void half(bool left, float z, std::array<float, 4> c) {
        const float e = 8.5f / 8.0f - 1.0f, far = left ? -3.0f : 3.0f;
        s.attrib(0, 3, {e, -3, z, e, 3, z, far, 0, z});
        s.call("glGetUniformLocation", {test::Calls::u(prog), test::Calls::s("color")},
               test::Calls::i(7));
        s.call("glUniform4f", {test::Calls::i(7), test::Calls::f(c[0]), test::Calls::f(c[1]),
                               test::Calls::f(c[2]), test::Calls::f(c[3])});
        s.draw_arrays(GL_TRIANGLES, 0, 3);
    }
    // Blits framebuffer 100 into the float target and reads pixel (x, y).
    void resolve(uint32_t filter = GL_NEAREST) {
        s.call("glBindFramebuffer", {test::Calls::u(kReadFb), test::Calls::u(100)});
        s.call("glBindFramebuffer", {test::Calls::u(kDrawFb), test::Calls::u(91)});
        s.call("glBlitFramebuffer",
               {test::Calls::i(0), test::Calls::i(0), test::Calls::i(size), test::Calls::i(size),
                test::Calls::i(0), test::Calls::i(0), test::Calls::i(16), test::Calls::i(16),
                test::Calls::u(GL_COLOR_BUFFER_BIT), test::Calls::u(filter)});
        // A clear of nothing makes the float target the current one for pixel().
        s.call("glBindFramebuffer", {test::Calls::u(GL_FRAMEBUFFER), test::Calls::u(91)});
        s.call("glClear", {test::Calls::u(0)});
    }
};

}  // namespace

TEST(Multisample, ResolveAveragesEachPixelsSamples) {
    EdgeScene e(4);
    e.half(true, 0.0f, {1, 1, 1, 1});
    const Counters& c = e.s.gpu().draws().back().counters;
    // One shader invocation a covered pixel, one colour write a covered sample.
    EXPECT_EQ(c.ps_invocations, 16u * 9);
    EXPECT_EQ(c.rs_samples, 16u * (8 * 4 + 2));
    EXPECT_EQ(c.pixels_written, 16u * (8 * 4 + 2));
    e.resolve();
    for (uint32_t y = 0; y < 16; ++y) {
        EXPECT_FLOAT_EQ(e.s.pixel(7, y)[0], 1.0f);
        EXPECT_FLOAT_EQ(e.s.pixel(8, y)[0], 0.5f) << "2 of 4 samples white";
        EXPECT_FLOAT_EQ(e.s.pixel(9, y)[0], 0.0f);
    }
}

TEST(Multisample, DepthIsTestedAndKeptPerSample) {
    EdgeScene e(4);
    // Red everywhere at depth 0.5 (NDC 0), green over the left half nearer,
    // then blue over the right half between them: in pixel 8, blue passes
    // exactly at the samples green did not cover. A depth buffer per pixel
    // would hold green's depth there and reject blue.
    e.s.call("glEnable", {test::Calls::u(GL_DEPTH_TEST)});
    e.half(true, 0.0f, {1, 0, 0, 1});
    e.half(false, 0.0f, {1, 0, 0, 1});
    e.half(true, -0.5f, {0, 1, 0, 1});
    e.half(false, -0.25f, {0, 0, 1, 1});
    e.resolve();
    for (uint32_t y = 0; y < 16; ++y) {
        const RGBA p = e.s.pixel(8, y);
        EXPECT_FLOAT_EQ(p[0], 0.0f) << y;
        EXPECT_FLOAT_EQ(p[1], 0.5f) << y;
        EXPECT_FLOAT_EQ(p[2], 0.5f) << y;
    }
}

TEST(Multisample, ScaledLinearBlitDownsamplesTwoByTwo) {
    // SSAA: the same edge at twice the size (x = 17 of 32) and a LINEAR
    // blit to 16x16 averages each 2x2 block: pixel 8 is source columns 16
    // (inside) and 17 (outside).
    EdgeScene e(0, 2);
    e.half(true, 0.0f, {1, 1, 1, 1});
    const Counters& c = e.s.gpu().draws().back().counters;
    EXPECT_EQ(c.ps_invocations, 32u * 17) << "one invocation a sample";
    e.resolve(GL_LINEAR);
    for (uint32_t y = 0; y < 16; ++y) {
        EXPECT_FLOAT_EQ(e.s.pixel(7, y)[0], 1.0f);
        EXPECT_FLOAT_EQ(e.s.pixel(8, y)[0], 0.5f);
        EXPECT_FLOAT_EQ(e.s.pixel(9, y)[0], 0.0f);
    }
}

TEST(Multisample, TexelFetchReadsOneSampleOfAMultisampleTexture) {
    test::GlScene s(16, 16);
    // The edge into a 4x multisample texture (texture 110 on framebuffer 111).
    s.call("glGenTextures", {test::Calls::i(1), test::Calls::arr(test::Calls::u(110))});
    s.call("glBindTexture", {test::Calls::u(kTex2DMs), test::Calls::u(110)});
    s.call("glTexStorage2DMultisample",
           {test::Calls::u(kTex2DMs), test::Calls::i(4), test::Calls::u(GL_RGBA8),
            test::Calls::i(16), test::Calls::i(16), test::Calls::u(1)});
    s.call("glGenFramebuffers", {test::Calls::i(1), test::Calls::arr(test::Calls::u(111))});
    s.call("glBindFramebuffer", {test::Calls::u(GL_FRAMEBUFFER), test::Calls::u(111)});
    s.call("glFramebufferTexture2D",
           {test::Calls::u(GL_FRAMEBUFFER), test::Calls::u(GL_COLOR_ATTACHMENT0),
            test::Calls::u(kTex2DMs), test::Calls::u(110), test::Calls::i(0)});
    s.call("glClear", {test::Calls::u(GL_COLOR_BUFFER_BIT)});
    const uint32_t draw = s.program(
        "attribute vec3 pos;\nvoid main() { gl_Position = vec4(pos, 1.0); }\n",
        "precision mediump float;\nvoid main() { gl_FragColor = vec4(1.0); }\n", {{"pos", 0}});
    (void)draw;
    const float e = 8.5f / 8.0f - 1.0f;
    s.attrib(0, 3, {e, -3, 0, e, 3, 0, -3, 0, 0});
    s.draw_arrays(GL_TRIANGLES, 0, 3);
    // Read it back sample by sample: (s0, s1, s2, s3).r into RGBA.
    s.float_target();
    s.program("#version 310 es\nin vec3 pos;\nvoid main() { gl_Position = vec4(pos, 1.0); }\n",
              "#version 310 es\nprecision highp float;\nuniform highp sampler2DMS t;\nout vec4 o;\n"
              "void main() { ivec2 p = ivec2(gl_FragCoord.xy);\n"
              "  o = vec4(texelFetch(t, p, 0).r, texelFetch(t, p, 1).r, texelFetch(t, p, 2).r, "
              "texelFetch(t, p, 3).r);\n"
              "  if (textureSize(t) != ivec2(16)) o = vec4(-1.0); }\n",
              {{"pos", 0}});
    s.call("glActiveTexture", {test::Calls::u(GL_TEXTURE0)});
    s.call("glBindTexture", {test::Calls::u(kTex2DMs), test::Calls::u(110)});
    s.attrib(0, 3, {-1, -1, 0, 3, -1, 0, -1, 3, 0});
    s.draw_arrays(GL_TRIANGLES, 0, 3);
    for (uint32_t y = 0; y < 16; ++y) {
        const RGBA p8 = s.pixel(8, y), p7 = s.pixel(7, y);
        EXPECT_FLOAT_EQ(p8[0], 1.0f) << y;  // x + 0.375 < 8.5
        EXPECT_FLOAT_EQ(p8[1], 0.0f) << y;  // x + 0.875
        EXPECT_FLOAT_EQ(p8[2], 1.0f) << y;  // x + 0.125
        EXPECT_FLOAT_EQ(p8[3], 0.0f) << y;  // x + 0.625
        EXPECT_FLOAT_EQ(p7[0] + p7[1] + p7[2] + p7[3], 4.0f) << y;
    }
}

TEST(Multisample, BadCountsAndResolvesAreGlErrors) {
    EdgeScene e(4);
    e.half(true, 0.0f, {1, 1, 1, 1});
    e.resolve();
    // More samples than supported: GL_INVALID_VALUE; the renderbuffer keeps its storage.
    e.s.call("glBindRenderbuffer", {test::Calls::u(kRenderbuffer), test::Calls::u(101)});
    e.s.call("glRenderbufferStorageMultisample",
             {test::Calls::u(kRenderbuffer), test::Calls::i(16), test::Calls::u(GL_RGBA8),
              test::Calls::i(16), test::Calls::i(16)});
    // A resolve between rectangles of different sizes: GL_INVALID_OPERATION, nothing copied.
    e.s.call("glBindFramebuffer", {test::Calls::u(kReadFb), test::Calls::u(100)});
    e.s.call("glBindFramebuffer", {test::Calls::u(kDrawFb), test::Calls::u(91)});
    e.s.call("glBlitFramebuffer",
             {test::Calls::i(0), test::Calls::i(0), test::Calls::i(8), test::Calls::i(8),
              test::Calls::i(0), test::Calls::i(0), test::Calls::i(16), test::Calls::i(16),
              test::Calls::u(GL_COLOR_BUFFER_BIT), test::Calls::u(GL_LINEAR)});
    const auto& errors = e.s.stats().gl_errors;
    EXPECT_EQ(errors.count("glRenderbufferStorageMultisample: 16 samples (at most 8)"), 1u);
    EXPECT_EQ(errors.count(
                  "glBlitFramebuffer: a multisample resolve between rectangles of different sizes"),
              1u);
    EXPECT_FLOAT_EQ(e.s.pixel(8, 3)[0], 0.5f) << "the earlier resolve is untouched";
}

TEST(Multisample, UnmodelledModesStopTheReplayNamingThem) {
    // Alpha-to-coverage and GL_MULTISAMPLE disabled change which samples a
    // fragment covers; the model does neither, so a draw that needs them
    // stops with an error rather than drawing something else.
    for (const uint32_t cap :
         {uint32_t(GL_SAMPLE_ALPHA_TO_COVERAGE), 0x809Du /* GL_MULTISAMPLE */}) {
        EdgeScene e(4);
        e.s.call(cap == GL_SAMPLE_ALPHA_TO_COVERAGE ? "glEnable" : "glDisable",
                 {test::Calls::u(cap)});
        try {
            e.half(true, 0.0f, {1, 1, 1, 1});
            ADD_FAILURE() << "drew with 0x" << std::hex << cap;
        } catch (const Error& err) {
            const std::string m = err.what();
            EXPECT_NE(m.find(cap == GL_SAMPLE_ALPHA_TO_COVERAGE ? "alpha-to-coverage"
                                                                : "GL_MULTISAMPLE disabled"),
                      std::string::npos)
                << m;
            EXPECT_NE(m.find("glDrawArrays"), std::string::npos) << m;
        }
    }
}

TEST(Multisample, AMultisampleWindowIsResolvedWhenSwapped) {
    // eglChooseConfig asked for EGL_SAMPLES 4: the window's buffers have 4
    // samples, and eglSwapBuffers shows them resolved (EGL 1.5 §3.10.3).
    test::GlScene s(16, 16, 4);
    s.program("attribute vec3 pos;\nvoid main() { gl_Position = vec4(pos, 1.0); }\n",
              "precision mediump float;\nvoid main() { gl_FragColor = vec4(1.0); }\n",
              {{"pos", 0}});
    const float e = 8.5f / 8.0f - 1.0f;
    s.attrib(0, 3, {e, -3, 0, e, 3, 0, -3, 0, 0});
    s.draw_arrays(GL_TRIANGLES, 0, 3);
    s.swap();
    ASSERT_EQ(s.frames().size(), 1u);
    const func::Image& img = s.frames()[0];
    ASSERT_EQ(img.width, 16u);
    for (uint32_t row = 0; row < 16; ++row) {
        const uint8_t* p = &img.rgb[(size_t(row) * 16) * 3];
        EXPECT_EQ(p[7 * 3], 255) << row;
        EXPECT_NEAR(p[8 * 3], 128, 1) << row << ": 2 of 4 samples";
        EXPECT_EQ(p[9 * 3], 0) << row;
    }
    // The same scene in a single-sample window: no pixel in between.
    test::GlScene one(16, 16);
    one.program("attribute vec3 pos;\nvoid main() { gl_Position = vec4(pos, 1.0); }\n",
                "precision mediump float;\nvoid main() { gl_FragColor = vec4(1.0); }\n",
                {{"pos", 0}});
    one.attrib(0, 3, {e, -3, 0, e, 3, 0, -3, 0, 0});
    one.draw_arrays(GL_TRIANGLES, 0, 3);
    one.swap();
    for (size_t i = 0; i < one.frames()[0].rgb.size(); ++i)
        EXPECT_TRUE(one.frames()[0].rgb[i] == 0 || one.frames()[0].rgb[i] == 255);
}

TEST(Multisample, CentroidInputsAreInterpolatedInsideTheCoverage) {
    // ES 3.2 §14.3.1.1: a centroid input is evaluated inside the pixel and
    // the primitive. In pixel 8, cut at x = 8.5, that is its first covered
    // sample, sample 0 at x = 8.375, where the pixel centre (8.5) lies on
    // the edge; fully covered pixels use their centres.
    EdgeScene e(4, 1, GL_RGBA32F);
    e.s.program(
        "#version 300 es\nin vec3 pos;\ncentroid out float c;\nout float m;\n"
        "void main() { gl_Position = vec4(pos, 1.0); c = (pos.x + 1.0) * 8.0; m = c; }\n",
        "#version 300 es\nprecision highp float;\ncentroid in float c;\nin float m;\nout vec4 o;\n"
        "void main() { o = vec4(c, m, 0.0, 1.0); }\n",
        {{"pos", 0}});
    const float edge = 8.5f / 8.0f - 1.0f;
    e.s.attrib(0, 3, {edge, -3, 0, edge, 3, 0, -3, 0, 0});
    e.s.draw_arrays(GL_TRIANGLES, 0, 3);
    e.resolve();
    for (uint32_t y = 0; y < 16; ++y) {
        // Two of four samples covered (the others keep the clear, 0).
        EXPECT_NEAR(e.s.pixel(8, y)[0], 8.375f / 2, 1e-4) << y << ": centroid";
        EXPECT_NEAR(e.s.pixel(8, y)[1], 8.5f / 2, 1e-4) << y << ": centre";
        EXPECT_NEAR(e.s.pixel(7, y)[0], 7.5f, 1e-4) << y;
        EXPECT_NEAR(e.s.pixel(7, y)[1], 7.5f, 1e-4) << y;
    }
}

TEST(Multisample, BlitRectanglesBeyondTheSurfacesAreClippedNotWalked) {
    // A LINEAR blit of the 32x32 SSAA target to a destination rectangle two
    // billion pixels wide: only the destination's 16x16 pixels are written
    // (the rest lie outside it), and it returns at once.
    EdgeScene e(0, 2);
    e.half(true, 0.0f, {1, 1, 1, 1});
    e.s.call("glBindFramebuffer", {test::Calls::u(kReadFb), test::Calls::u(100)});
    e.s.call("glBindFramebuffer", {test::Calls::u(kDrawFb), test::Calls::u(91)});
    e.s.call("glBlitFramebuffer",
             {test::Calls::i(0), test::Calls::i(0), test::Calls::i(32), test::Calls::i(32),
              test::Calls::i(-1000000000), test::Calls::i(-1000000000), test::Calls::i(1000000000),
              test::Calls::i(1000000000), test::Calls::u(GL_COLOR_BUFFER_BIT),
              test::Calls::u(GL_LINEAR)});
    e.s.call("glBindFramebuffer", {test::Calls::u(GL_FRAMEBUFFER), test::Calls::u(91)});
    e.s.call("glClear", {test::Calls::u(0)});
    // The window's 16 pixels sample the middle of the source: its left half (x < 17 of 32) is
    // white.
    EXPECT_FLOAT_EQ(e.s.pixel(0, 8)[0], 1.0f);
    EXPECT_FLOAT_EQ(e.s.pixel(15, 8)[0], 1.0f);
}

TEST(Multisample, DepthBlitsCopyTheDepthThatLaterDrawsTestAgainst) {
    // ES 3.2 §16.2.1: glBlitFramebuffer with GL_DEPTH_BUFFER_BIT copies the
    // read framebuffer's depth (NEAREST, same format) into the draw
    // framebuffer's. A G-buffer pass's depth blitted into the window lets a
    // later forward pass there be occluded by it.
    test::GlScene s(16, 16);
    s.call("glGenRenderbuffers", {test::Calls::i(1), test::Calls::arr(test::Calls::u(102))});
    s.call("glBindRenderbuffer", {test::Calls::u(kRenderbuffer), test::Calls::u(102)});
    s.call("glRenderbufferStorage",
           {test::Calls::u(kRenderbuffer), test::Calls::u(GL_DEPTH24_STENCIL8), test::Calls::i(16),
            test::Calls::i(16)});
    s.call("glGenFramebuffers", {test::Calls::i(1), test::Calls::arr(test::Calls::u(100))});
    s.call("glBindFramebuffer", {test::Calls::u(GL_FRAMEBUFFER), test::Calls::u(100)});
    s.call("glFramebufferRenderbuffer",
           {test::Calls::u(GL_FRAMEBUFFER), test::Calls::u(GL_DEPTH_ATTACHMENT),
            test::Calls::u(kRenderbuffer), test::Calls::u(102)});
    s.call("glEnable", {test::Calls::u(GL_DEPTH_TEST)});
    s.call("glClear", {test::Calls::u(GL_DEPTH_BUFFER_BIT)});
    s.program("attribute vec3 pos;\nvoid main() { gl_Position = vec4(pos, 1.0); }\n",
              "precision mediump float;\nvoid main() { gl_FragColor = vec4(1.0); }\n",
              {{"pos", 0}});
    const float e = 8.5f / 8.0f - 1.0f;
    s.attrib(0, 3, {e, -3, -0.5f, e, 3, -0.5f, -3, 0, -0.5f});  // the left half, near
    s.draw_arrays(GL_TRIANGLES, 0, 3);
    // Into the window: its depth cleared to 1, then the FBO's blitted over it.
    s.call("glBindFramebuffer", {test::Calls::u(GL_FRAMEBUFFER), test::Calls::u(0)});
    s.call("glClear", {test::Calls::u(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT)});
    s.call("glBindFramebuffer", {test::Calls::u(kReadFb), test::Calls::u(100)});
    s.call("glBlitFramebuffer",
           {test::Calls::i(0), test::Calls::i(0), test::Calls::i(16), test::Calls::i(16),
            test::Calls::i(0), test::Calls::i(0), test::Calls::i(16), test::Calls::i(16),
            test::Calls::u(GL_DEPTH_BUFFER_BIT), test::Calls::u(GL_NEAREST)});
    // A full-window quad at NDC depth 0: behind the blitted left half.
    s.attrib(0, 3, {-1, -1, 0, 3, -1, 0, -1, 3, 0});
    s.draw_arrays(GL_TRIANGLES, 0, 3);
    s.swap();
    const func::Image& img = s.frames().at(0);
    for (uint32_t row = 0; row < 16; ++row) {
        EXPECT_EQ(img.rgb[(size_t(row) * 16 + 7) * 3], 0)
            << row << ": occluded by the blitted depth";
        EXPECT_EQ(img.rgb[(size_t(row) * 16 + 9) * 3], 255) << row;
    }
    // LINEAR is not allowed for depth (GL_INVALID_OPERATION).
    s.call("glBlitFramebuffer",
           {test::Calls::i(0), test::Calls::i(0), test::Calls::i(16), test::Calls::i(16),
            test::Calls::i(0), test::Calls::i(0), test::Calls::i(16), test::Calls::i(16),
            test::Calls::u(GL_DEPTH_BUFFER_BIT), test::Calls::u(GL_LINEAR)});
    EXPECT_EQ(
        s.stats().gl_errors.count("glBlitFramebuffer: depth or stencil blit with LINEAR filtering"),
        1u);
}

TEST(Multisample, StreamsThatPresentOrCopyIntoMultisampleSurfacesAreErrors) {
    // The driver resolves before it presents and never copies into a
    // multisample surface; a command stream that does is refused by name
    // instead of showing or writing sample slots as if they were pixels.
    func::FunctionalGpu gpu{func::PipelineConfig{}};
    const gcs::SurfaceDesc ms{
        func::GpuMemory::kBase + 0x10000, 8, 8, gcs::Format::RGBA8, {8, 8}, 4};
    const gcs::SurfaceDesc one{func::GpuMemory::kBase + 0x20000, 8, 8, gcs::Format::RGBA8, {8, 8}};
    try {
        gpu.execute(gcs::PresentPkt{1, 0, ms});
        ADD_FAILURE() << "a 4-sample surface was presented";
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("PRESENT of a 4-sample surface"), std::string::npos)
            << e.what();
    }
    try {
        gpu.execute(gcs::CopySurfacePkt{one, ms, 0, 0, 0, 0, 8, 8});
        ADD_FAILURE() << "a copy into a 4-sample surface was run";
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("COPY_SURFACE into a 4-sample surface"),
                  std::string::npos)
            << e.what();
    }
}
