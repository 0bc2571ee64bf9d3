// Pixel rectangles (issue 20): the raster position, glBitmap, glDrawPixels
// and glCopyPixels, lowered in the driver into draws of a rectangle whose
// fragments read a transient image, and stencil writes by the copy engine.
// Each expectation follows the GL 2.1 specification's words, quoted.

#include <gtest/gtest.h>

#include <cstring>

#include "support/gl_scene.hpp"

using namespace gpusim;
using test::Calls;

namespace {

constexpr uint32_t kProjection = 0x1701;
constexpr uint32_t kStencilIndex = 0x1901, kDepthComponent = 0x1902, kLuminance = 0x1909;
constexpr uint32_t kCopyColor = 0x1800;
constexpr uint32_t kUnpackSwapBytes = 0x0CF0, kUnpackLsbFirst = 0x0CF1;
constexpr uint32_t kCompile = 0x1300;
constexpr uint32_t kTexture2D = 0x0DE1;

template <typename T>
std::vector<uint8_t> bytes_of(const std::vector<T>& v) {
    std::vector<uint8_t> b(v.size() * sizeof(T));
    std::memcpy(b.data(), v.data(), b.size());
    return b;
}

// A desktop compatibility context drawing into an 8x8 RGBA32F target,
// cleared to zero, with a projection that maps object (x, y) to window
// (x, y); with `depth_stencil` also a D24S8 renderbuffer.
struct Pixels {
    test::GlScene s{8, 8, 0, true};
    explicit Pixels(bool depth_stencil = false) {
        s.float_target();
        if (depth_stencil) {
            call("glGenRenderbuffers", {Calls::i(1), Calls::arr(Calls::u(92))});
            call("glBindRenderbuffer", {Calls::u(GL_RENDERBUFFER), Calls::u(92)});
            call("glRenderbufferStorage", {Calls::u(GL_RENDERBUFFER), Calls::u(GL_DEPTH24_STENCIL8),
                                           Calls::i(8), Calls::i(8)});
            call("glFramebufferRenderbuffer",
                 {Calls::u(GL_FRAMEBUFFER), Calls::u(GL_DEPTH_STENCIL_ATTACHMENT),
                  Calls::u(GL_RENDERBUFFER), Calls::u(92)});
        }
        call("glClear",
             {Calls::u(GL_COLOR_BUFFER_BIT |
                       (depth_stencil ? GL_DEPTH_BUFFER_BIT | GL_STENCIL_BUFFER_BIT : 0))});
        call("glMatrixMode", {Calls::u(kProjection)});
        f("glOrtho", {0, 8, 0, 8, -1, 1});
    }
    void call(const std::string& n, std::vector<trace::Value> a) { s.call(n, std::move(a)); }
    void f(const std::string& n, std::initializer_list<float> v) {
        std::vector<trace::Value> a;
        for (float x : v) a.push_back(Calls::f(x));
        s.call(n, std::move(a));
    }
    void window_pos(int x, int y) { call("glWindowPos2i", {Calls::i(x), Calls::i(y)}); }
    void draw_pixels(int w, int h, uint32_t format, uint32_t type, const std::vector<uint8_t>& d) {
        call("glDrawPixels",
             {Calls::i(w), Calls::i(h), Calls::u(format), Calls::u(type), Calls::blob(d)});
    }
    void bitmap(int w, int h, float xo, float yo, float xm, float ym,
                const std::vector<uint8_t>& bits) {
        call("glBitmap", {Calls::i(w), Calls::i(h), Calls::f(xo), Calls::f(yo), Calls::f(xm),
                          Calls::f(ym), Calls::blob(bits)});
    }
    void expect(uint32_t x, uint32_t y, float r, float g, float b, float a) {
        const func::RGBA c = s.pixel(x, y);
        EXPECT_NEAR(c[0], r, 1e-5f) << "(" << x << ", " << y << ")";
        EXPECT_NEAR(c[1], g, 1e-5f) << "(" << x << ", " << y << ")";
        EXPECT_NEAR(c[2], b, 1e-5f) << "(" << x << ", " << y << ")";
        EXPECT_NEAR(c[3], a, 1e-5f) << "(" << x << ", " << y << ")";
    }
};

}  // namespace

// GL 2.1 §2.13: "The current raster position ... is set using RasterPos ...
// the current raster color [is] ... the current color" when it is set, and
// §3.7: "Bitmap ... a fragment is produced [for each 1 bit] ... the
// associated data of the current raster position", at "(floor(xr - xo) +
// i, floor(yr - yo) + j)"; "the raster position is updated: xr <- xr +
// xmove, yr <- yr + ymove".
TEST(Pixels, BitmapsTakeTheRasterColourAndMoveTheRasterPosition) {
    Pixels p;
    p.f("glColor3f", {0, 1, 0});
    p.call("glRasterPos2i", {Calls::i(2), Calls::i(3)});
    p.f("glColor3f", {0, 0, 1});  // after the raster position: not its colour
    // Two bits, the first set (most significant bit first).
    p.bitmap(2, 1, 0, 0, 3, 1, {0x80, 0, 0, 0});
    p.bitmap(1, 1, 0, 0, 0, 0, {0x80});
    p.expect(2, 3, 0, 1, 0, 1);
    p.expect(3, 3, 0, 0, 0, 0);  // the 0 bit makes no fragment
    p.expect(5, 4, 0, 1, 0, 1);  // (2 + 3, 3 + 1)
    p.expect(4, 4, 0, 0, 0, 0);
}

// §2.13: "If [the raster position] is culled, then the raster position
// valid bit is cleared"; §3.7: "If the current raster position is invalid,
// the bitmap is ignored". glWindowPos always gives a valid one.
TEST(Pixels, AClippedRasterPositionIsInvalidAndDrawsNothing) {
    Pixels p;
    p.f("glRasterPos3f", {2, 2, 5});  // beyond the far plane of glOrtho(..., -1, 1)
    p.bitmap(1, 1, 0, 0, 1, 0, {0x80});
    p.draw_pixels(1, 1, GL_RGBA, GL_FLOAT, bytes_of<float>({1, 1, 1, 1}));
    for (uint32_t x = 0; x < 8; ++x) p.expect(x, 2, 0, 0, 0, 0);
    p.window_pos(2, 2);
    p.bitmap(1, 1, 0, 0, 1, 0, {0x80});
    p.expect(2, 2, 1, 1, 1, 1);  // the initial colour, white
}

// §3.6.4: "If a particular group ... is the nth in a row and belongs to the
// mth row, consider the region in window coordinates bounded by the
// rectangle with corners (xr + zx n, yr + zy m) and (xr + zx (n + 1), yr +
// zy (m + 1)) ... Any fragments whose centers lie inside of this rectangle
// (or on its bottom or left boundaries) are produced".
TEST(Pixels, DrawPixelsZoomsEachGroupOverItsRectangle) {
    Pixels p;
    const std::vector<float> image{1, 0, 0, 1, 0, 1, 0, 1,   // row 0: red, green
                                   0, 0, 1, 1, 1, 1, 1, 1};  // row 1: blue, white
    p.window_pos(1, 2);
    p.f("glPixelZoom", {2, 1});
    p.draw_pixels(2, 2, GL_RGBA, GL_FLOAT, bytes_of(image));
    for (uint32_t x : {1u, 2u}) {
        p.expect(x, 2, 1, 0, 0, 1);
        p.expect(x, 3, 0, 0, 1, 1);
    }
    for (uint32_t x : {3u, 4u}) {
        p.expect(x, 2, 0, 1, 0, 1);
        p.expect(x, 3, 1, 1, 1, 1);
    }
    p.expect(0, 2, 0, 0, 0, 0);
    p.expect(5, 2, 0, 0, 0, 0);
    // A negative zoom draws the rows downwards from the raster position.
    p.window_pos(6, 7);
    p.f("glPixelZoom", {1, -1});
    p.draw_pixels(2, 2, GL_RGBA, GL_FLOAT, bytes_of(image));
    p.expect(6, 6, 1, 0, 0, 1);
    p.expect(7, 6, 0, 1, 0, 1);
    p.expect(6, 5, 0, 0, 1, 1);
    p.expect(6, 7, 0, 0, 0, 0);
}

// §3.6.4: the fragments "are treated just like the fragments generated by
// rasterizing points, lines, or polygons. Texture mapping, fog, and all the
// fragment operations are applied": GL_MODULATE multiplies each group's
// colour by the texture at the raster position's coordinates.
TEST(Pixels, DrawPixelsFragmentsAreTextured) {
    Pixels p;
    p.call("glGenTextures", {Calls::i(1), Calls::arr(Calls::u(5))});
    p.call("glBindTexture", {Calls::u(kTexture2D), Calls::u(5)});
    p.call("glTexImage2D", {Calls::u(kTexture2D), Calls::i(0), Calls::u(GL_RGBA), Calls::i(1),
                            Calls::i(1), Calls::i(0), Calls::u(GL_RGBA), Calls::u(GL_FLOAT),
                            Calls::blob(bytes_of<float>({0.5f, 0.5f, 0.5f, 1}))});
    p.call("glTexParameteri",
           {Calls::u(kTexture2D), Calls::u(GL_TEXTURE_MIN_FILTER), Calls::u(GL_NEAREST)});
    p.call("glEnable", {Calls::u(kTexture2D)});
    p.window_pos(0, 0);
    p.draw_pixels(1, 1, GL_RGBA, GL_FLOAT, bytes_of<float>({1, 0.5f, 0.25f, 1}));
    p.expect(0, 0, 0.5f, 0.25f, 0.125f, 1);
}

// §3.6.4: depth components give each fragment its depth, "the color ...
// [is] the current raster color", and the depth test applies to them.
TEST(Pixels, DepthComponentsPassTheDepthTestWithTheRasterColour) {
    Pixels p(true);
    p.call("glClearDepth", {Calls::f(0.5f)});
    p.call("glClear", {Calls::u(GL_DEPTH_BUFFER_BIT)});
    p.call("glEnable", {Calls::u(GL_DEPTH_TEST)});
    p.f("glColor3f", {1, 0, 0});
    p.window_pos(0, 0);
    p.draw_pixels(2, 1, kDepthComponent, GL_FLOAT, bytes_of<float>({0.25f, 0.75f}));
    p.expect(0, 0, 1, 0, 0, 1);
    p.expect(1, 0, 0, 0, 0, 0);  // 0.75 is not less than 0.5
    EXPECT_NEAR(p.s.depth_stencil(0, 0).first, 0.25f, 1e-6f);
    EXPECT_NEAR(p.s.depth_stencil(1, 0).first, 0.5f, 1e-6f);
}

// §4.3.1: stencil indices are "treated as a fragment for purposes of the
// pixel ownership and scissor tests; all other per-fragment operations are
// bypassed ... each stencil index is written ... subject to the current
// setting of StencilMask".
TEST(Pixels, StencilIndicesBypassTheStencilTestButNotTheScissorOrMask) {
    Pixels p(true);
    p.call("glEnable", {Calls::u(GL_STENCIL_TEST)});
    p.call("glStencilFunc", {Calls::u(GL_NEVER), Calls::i(0), Calls::u(0xff)});
    p.call("glStencilMask", {Calls::u(0x0f)});
    p.call("glEnable", {Calls::u(GL_SCISSOR_TEST)});
    p.call("glScissor", {Calls::i(0), Calls::i(0), Calls::i(2), Calls::i(8)});
    p.window_pos(1, 1);
    p.draw_pixels(2, 1, kStencilIndex, GL_UNSIGNED_BYTE, {0xf3, 0xff});
    EXPECT_EQ(p.s.depth_stencil(1, 1).second, 0x03);
    EXPECT_EQ(p.s.depth_stencil(2, 1).second, 0);  // outside the scissor box
    EXPECT_EQ(p.s.depth_stencil(0, 1).second, 0);
    EXPECT_NEAR(p.s.depth_stencil(1, 1).first, 1.0f, 1e-6f);  // the depth is kept
    p.expect(1, 1, 0, 0, 0, 0);                               // and so is the colour
}

// §4.3.3: CopyPixels acts "as if the pixels were read by ReadPixels and
// then written by DrawPixels": an overlapping copy reads the pixels as they
// were.
TEST(Pixels, CopyPixelsOfAnOverlappingRectangleCopiesTheOriginal) {
    Pixels p;
    p.window_pos(0, 0);
    p.draw_pixels(2, 1, GL_RGBA, GL_FLOAT, bytes_of<float>({1, 0, 0, 1, 0, 1, 0, 1}));
    p.window_pos(1, 0);
    p.call("glCopyPixels",
           {Calls::i(0), Calls::i(0), Calls::i(2), Calls::i(1), Calls::u(kCopyColor)});
    p.expect(0, 0, 1, 0, 0, 1);
    p.expect(1, 0, 1, 0, 0, 1);
    p.expect(2, 0, 0, 1, 0, 1);
}

// GL 4.6 §8.4.4.1: rows of UNPACK_ROW_LENGTH pixels, the first
// UNPACK_SKIP_ROWS rows and UNPACK_SKIP_PIXELS pixels skipped, and "if
// UNPACK_SWAP_BYTES is enabled, byte swapping of each element"; a
// luminance group becomes (L, L, L, 1) (§8.4.4.2, "Conversion to RGB").
TEST(Pixels, TheUnpackStateSelectsAndSwapsTheImage) {
    Pixels p;
    p.call("glPixelStorei", {Calls::u(GL_UNPACK_ROW_LENGTH), Calls::i(3)});
    p.call("glPixelStorei", {Calls::u(GL_UNPACK_SKIP_ROWS), Calls::i(1)});
    p.call("glPixelStorei", {Calls::u(GL_UNPACK_SKIP_PIXELS), Calls::i(1)});
    p.call("glPixelStorei", {Calls::u(kUnpackSwapBytes), Calls::i(1)});
    // Two rows of three big-endian 16-bit luminances, padded to the default
    // alignment of 4 (8 bytes a row); row 1's last two are drawn.
    const std::vector<uint8_t> image{0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0,
                                     0,    0xff, 0xff, 0x80, 0x00, 0x40, 0x00};
    p.window_pos(0, 0);
    p.draw_pixels(2, 1, kLuminance, GL_UNSIGNED_SHORT, image);
    const float a = 32768.0f / 65535.0f, b = 16384.0f / 65535.0f;
    p.expect(0, 0, a, a, a, 1);
    p.expect(1, 0, b, b, b, 1);
}

// GL 2.1 §3.6.4 (bitmaps, after Table 3.8): "If UNPACK_LSB_FIRST is TRUE,
// the bits ... [are] ordered from least significant to most significant";
// §5.4: a display list's pixel data are "unpacked ... when the command is
// compiled", with the unpack state of that time.
TEST(Pixels, DisplayListBitmapsUnpackAsTheyWereCompiled) {
    Pixels p;
    p.window_pos(3, 3);
    p.call("glPixelStorei", {Calls::u(kUnpackLsbFirst), Calls::i(1)});
    p.call("glNewList", {Calls::u(1), Calls::u(kCompile)});
    p.bitmap(1, 1, 0, 0, 0, 0, {0x01});
    p.call("glEndList", {});
    p.call("glPixelStorei", {Calls::u(kUnpackLsbFirst), Calls::i(0)});
    p.expect(3, 3, 0, 0, 0, 0);  // compiled, not executed
    p.call("glCallList", {Calls::u(1)});
    p.expect(3, 3, 1, 1, 1, 1);
}

// GL 2.1 §3.5.2: "If the stipple bit is zero, then the fragment is
// discarded"; the bit of window (x, y) is column x mod 32 of row y mod 32
// of the pattern, "unpacked from memory ... as if DrawPixels with format
// COLOR_INDEX and type BITMAP" (the first pixel the most significant bit).
// Pixel rectangles are not polygons, and are not stippled.
TEST(Pixels, PolygonStippleKeepsTheFragmentsOfItsSetBits) {
    Pixels p;
    // As apitrace records it: an array of its 128 bytes.
    std::vector<trace::Value> pattern;
    for (size_t y = 0; y < 32; ++y)
        for (size_t b = 0; b < 4; ++b) pattern.push_back(Calls::u(y % 2 ? 0x55 : 0xAA));
    p.call("glPolygonStipple", {trace::Value::array(std::move(pattern))});
    p.call("glEnable", {Calls::u(0x0B42 /* GL_POLYGON_STIPPLE */)});
    p.f("glColor3f", {1, 0, 0});
    p.f("glRectf", {0, 0, 8, 8});
    for (uint32_t y = 0; y < 8; ++y)
        for (uint32_t x = 0; x < 8; ++x) {
            const float r = (x + y) % 2 ? 0.0f : 1.0f;
            p.expect(x, y, r, 0, 0, r);
        }
    p.window_pos(1, 0);
    p.draw_pixels(1, 1, GL_RGBA, GL_FLOAT, bytes_of<float>({0, 1, 0, 1}));
    p.expect(1, 0, 0, 1, 0, 1);
}

// GL 2.1 §5.2: "In selection mode, no fragments are rendered into the
// framebuffer" (§5.3 the same of feedback); rendering resumes with
// glRenderMode(GL_RENDER).
TEST(Pixels, SelectionModeDrawsNothing) {
    Pixels p;
    p.call("glSelectBuffer",
           {Calls::i(4), Calls::arr(Calls::u(0), Calls::u(0), Calls::u(0), Calls::u(0))});
    p.call("glRenderMode", {Calls::u(0x1C02 /* GL_SELECT */)});
    p.call("glInitNames", {});
    p.call("glPushName", {Calls::u(1)});
    p.f("glColor3f", {1, 0, 0});
    p.f("glRectf", {0, 0, 8, 8});
    p.call("glClearColor", {Calls::f(1), Calls::f(1), Calls::f(1), Calls::f(1)});
    p.call("glClear", {Calls::u(GL_COLOR_BUFFER_BIT)});
    p.expect(3, 3, 0, 0, 0, 0);
    p.call("glRenderMode", {Calls::u(0x1C00 /* GL_RENDER */)});
    p.f("glRectf", {0, 0, 8, 8});
    p.expect(3, 3, 1, 0, 0, 1);
}

// GL 2.1 §3.6.5: "each component is multiplied by an appropriate signed
// scale factor: RED_SCALE for an R component ... and added to a signed bias"
// before the final conversion clamps it; texture images go through the same
// operations (§3.8.1), depth values through DEPTH_SCALE and DEPTH_BIAS.
TEST(Pixels, PixelTransferScalesAndBiasesImages) {
    Pixels p(true);
    p.call("glPixelTransferf", {Calls::u(0x0D14 /* GL_RED_SCALE */), Calls::f(0.5f)});
    p.call("glPixelTransferf", {Calls::u(0x0D19 /* GL_GREEN_BIAS */), Calls::f(0.25f)});
    p.call("glPixelTransferf", {Calls::u(0x0D1D /* GL_ALPHA_BIAS */), Calls::f(-2.0f)});
    p.window_pos(0, 0);
    p.draw_pixels(1, 1, GL_RGBA, GL_FLOAT, bytes_of<float>({0.5f, 0.5f, 0.5f, 1}));
    p.expect(0, 0, 0.25f, 0.75f, 0.5f, 0);  // alpha -1 clamped to 0
    // A texture image: modulated by a white primary colour it shows as stored.
    p.call("glGenTextures", {Calls::i(1), Calls::arr(Calls::u(6))});
    p.call("glBindTexture", {Calls::u(kTexture2D), Calls::u(6)});
    p.call("glTexImage2D", {Calls::u(kTexture2D), Calls::i(0), Calls::u(GL_RGBA), Calls::i(1),
                            Calls::i(1), Calls::i(0), Calls::u(GL_RGBA), Calls::u(GL_FLOAT),
                            Calls::blob(bytes_of<float>({1, 0, 1, 1}))});
    p.call("glPixelTransferf", {Calls::u(0x0D14), Calls::f(1)});
    p.call("glPixelTransferf", {Calls::u(0x0D19), Calls::f(0)});
    p.call("glPixelTransferf", {Calls::u(0x0D1D), Calls::f(0)});
    p.call("glTexParameteri",
           {Calls::u(kTexture2D), Calls::u(GL_TEXTURE_MIN_FILTER), Calls::u(GL_NEAREST)});
    p.call("glEnable", {Calls::u(kTexture2D)});
    p.f("glColor3f", {1, 1, 1});
    p.f("glRectf", {2, 0, 3, 1});
    p.expect(2, 0, 0.5f, 0.25f, 1, 0);
    // Depth: 0.5 * 2 - 0.25 (written where the depth test passes).
    p.call("glEnable", {Calls::u(GL_DEPTH_TEST)});
    p.call("glDepthFunc", {Calls::u(GL_ALWAYS)});
    p.call("glPixelTransferf", {Calls::u(0x0D1E /* GL_DEPTH_SCALE */), Calls::f(2)});
    p.call("glPixelTransferf", {Calls::u(0x0D1F /* GL_DEPTH_BIAS */), Calls::f(-0.25f)});
    p.window_pos(4, 0);
    p.draw_pixels(1, 1, kDepthComponent, GL_FLOAT, bytes_of<float>({0.5f}));
    EXPECT_NEAR(p.s.depth_stencil(4, 0).first, 0.75f, 1e-6f);
}

// GL 2.1 §3.4.2: with line stipple "a fragment is produced only if the bit
// b [= floor(s / r) mod 16] of the pattern is 1", s counting the fragments
// along the line; "s is reset to 0 whenever a Begin occurs, and before
// every line segment in a group of independent segments", so a strip
// carries it from one segment to the next.
TEST(Pixels, LineStippleCountsAlongStripsAndRestartsForEachIndependentLine) {
    Pixels p;
    p.call("glEnable", {Calls::u(0x0B24 /* GL_LINE_STIPPLE */)});
    p.call("glLineStipple", {Calls::i(1), Calls::u(0x000F)});  // four on, twelve off
    auto line = [&](uint32_t mode, float y) {
        p.call("glBegin", {Calls::u(mode)});
        p.f("glVertex2f", {0, y});
        p.f("glVertex2f", {4, y});
        if (mode == GL_LINES) p.f("glVertex2f", {4, y});
        p.f("glVertex2f", {8, y});
        p.call("glEnd", {});
    };
    line(GL_LINE_STRIP, 2.5f);
    line(GL_LINES, 5.5f);
    for (uint32_t x = 0; x < 8; ++x) {
        const float strip = x < 4 ? 1.0f : 0.0f;  // s = x along the strip
        p.expect(x, 2, strip, strip, strip, strip);
        p.expect(x, 5, 1, 1, 1, 1);  // s = x mod 4: each segment starts again
    }
    // The repeat factor: each bit covers r fragments.
    p.call("glClear", {Calls::u(GL_COLOR_BUFFER_BIT)});
    p.call("glLineStipple", {Calls::i(2), Calls::u(0x0005)});
    line(GL_LINE_STRIP, 2.5f);
    for (uint32_t x = 0; x < 8; ++x) {
        const float on = (x / 2) % 2 == 0 && x < 6 ? 1.0f : 0.0f;  // bits 0 and 2
        p.expect(x, 2, on, on, on, on);
    }
}

// GL 4.6 §18.3.3: glCopyImageSubData copies a region of texels between
// images "without any conversion": here 2x1 texels of a texture into the
// render target's texture (both RGBA32F), and a copy between two formats,
// which the copy engine would convert, stops with an error naming it.
TEST(Pixels, CopyImageSubDataCopiesTexelsBetweenImagesOfOneFormat) {
    Pixels p;
    p.call("glGenTextures", {Calls::i(1), Calls::arr(Calls::u(7))});
    p.call("glBindTexture", {Calls::u(kTexture2D), Calls::u(7)});
    p.call("glTexImage2D", {Calls::u(kTexture2D), Calls::i(0), Calls::u(GL_RGBA), Calls::i(2),
                            Calls::i(2), Calls::i(0), Calls::u(GL_RGBA), Calls::u(GL_FLOAT),
                            Calls::blob(bytes_of<float>(
                                {0.25f, 0, 0, 1, 0, 0.5f, 0, 1, 0, 0, 0.75f, 1, 1, 1, 1, 0.5f}))});
    // Row 1 (texels (0, 1) and (1, 1)) to (3, 4) of texture 90, the target.
    p.call("glCopyImageSubData",
           {Calls::u(7), Calls::u(kTexture2D), Calls::i(0), Calls::i(0), Calls::i(1), Calls::i(0),
            Calls::u(90), Calls::u(kTexture2D), Calls::i(0), Calls::i(3), Calls::i(4), Calls::i(0),
            Calls::i(2), Calls::i(1), Calls::i(1)});
    p.expect(3, 4, 0, 0, 0.75f, 1);
    p.expect(4, 4, 1, 1, 1, 0.5f);
    p.expect(3, 3, 0, 0, 0, 0);
    p.call("glGenTextures", {Calls::i(1), Calls::arr(Calls::u(8))});
    p.call("glBindTexture", {Calls::u(kTexture2D), Calls::u(8)});
    p.call("glTexImage2D", {Calls::u(kTexture2D), Calls::i(0), Calls::u(GL_RGBA), Calls::i(2),
                            Calls::i(2), Calls::i(0), Calls::u(GL_RGBA), Calls::u(GL_UNSIGNED_BYTE),
                            Calls::blob(std::vector<uint8_t>(16))});
    EXPECT_THROW(p.call("glCopyImageSubData",
                        {Calls::u(8), Calls::u(kTexture2D), Calls::i(0), Calls::i(0), Calls::i(0),
                         Calls::i(0), Calls::u(90), Calls::u(kTexture2D), Calls::i(0), Calls::i(0),
                         Calls::i(0), Calls::i(0), Calls::i(1), Calls::i(1), Calls::i(1)}),
                 Error);
}

namespace {

// A GLX window with an accumulation buffer, a compatibility context and a
// projection mapping object (x, y) to window (x, y).
struct Accum {
    test::GlScene s{test::GlScene::GlxAccum{}, 8, 8};
    Accum() {
        s.call("glMatrixMode", {Calls::u(kProjection)});
        std::vector<trace::Value> a;
        for (float x : {0.0f, 8.0f, 0.0f, 8.0f, -1.0f, 1.0f}) a.push_back(Calls::f(x));
        s.call("glOrtho", std::move(a));
        s.call("glClear", {Calls::u(GL_COLOR_BUFFER_BIT)});
    }
    void fill(float r, float g, float b, float a) {
        s.call("glColor4f", {Calls::f(r), Calls::f(g), Calls::f(b), Calls::f(a)});
        s.call("glRectf", {Calls::f(0), Calls::f(0), Calls::f(8), Calls::f(8)});
    }
    void accum(uint32_t op, float value) { s.call("glAccum", {Calls::u(op), Calls::f(value)}); }
    // The window's pixel as the bytes it stores.
    std::array<int, 4> at(uint32_t x, uint32_t y) {
        const func::RGBA c = s.pixel(x, y);
        return {int(std::lround(c[0] * 255)), int(std::lround(c[1] * 255)),
                int(std::lround(c[2] * 255)), int(std::lround(c[3] * 255))};
    }
};

constexpr uint32_t kAccum = 0x0100, kLoad = 0x0101, kReturn = 0x0102, kMult = 0x0103, kAdd = 0x0104,
                   kAccumBufferBit = 0x0200;

// Mesa's accumulation buffer stores c as the int16 FLOAT_TO_SHORT(c) when
// cleared and (GLshort)(c * 32767) when loaded; GL_RETURN writes
// s * value / 32767 to the colour buffer. A GLX window's colour buffer on
// Mesa is sRGB-capable, and accum.c reads and writes it through that
// format: the bytes are sRGB-encoded values.
int returned(int s, float value = 1.0f) {
    const float linear = std::clamp(float(s) * (value / 32767.0f), 0.0f, 1.0f);
    return int(std::lround(func::linear_to_srgb(linear) * 255.0f));
}
int cleared(float c) {
    return (int(65535.0f * c) - 1) / 2;
}
int loaded(int byte, float value) {
    return int(func::srgb_to_linear(float(byte) / 255.0f) * (value * 32767.0f));
}

}  // namespace

TEST(Pixels, TheAccumulationBufferClearsLoadsAccumulatesAndReturns) {
    // GL 2.1 §4.2.3: glClearAccum's values are "clamped to the range [-1, 1]".
    // §4.2.4: "LOAD ... the value ... replaces the corresponding accumulation
    // buffer value"; "ACCUM obtains R, G, B, and A components from the buffer
    // currently selected for reading ... multiplied by value and then added";
    // "RETURN ... each component is multiplied by value ... and the result
    // ... written to the color buffers currently enabled for color writing";
    // "MULT multiplies each R, G, B, and A in the accumulation buffer by value";
    // "ADD is the same as MULT except that value is added".
    Accum a;
    a.s.call("glClearAccum", {Calls::f(0.25f), Calls::f(0.5f), Calls::f(-2.0f), Calls::f(1.0f)});
    a.s.call("glClear", {Calls::u(kAccumBufferBit)});
    a.accum(kReturn, 1.0f);
    EXPECT_EQ(cleared(0.5f), 16383) << "FLOAT_TO_SHORT(0.5): one short of 32767 / 2";
    EXPECT_EQ(a.at(3, 3), (std::array<int, 4>{returned(cleared(0.25f)), returned(cleared(0.5f)), 0,
                                              returned(cleared(1.0f))}));
    // Two images averaged, as an antialiasing or motion-blur loop does.
    a.fill(0.2f, 0.4f, 0.6f, 1.0f);  // bytes 51, 102, 153: drawn as they are
    a.accum(kLoad, 0.5f);
    a.fill(0.8f, 0.0f, 1.0f, 1.0f);  // bytes 204, 0, 255
    a.accum(kAccum, 0.5f);
    a.accum(kReturn, 1.0f);
    const int r = loaded(51, 0.5f) + loaded(204, 0.5f), g = loaded(102, 0.5f) + loaded(0, 0.5f);
    const int b = loaded(153, 0.5f) + loaded(255, 0.5f);
    EXPECT_EQ(r, 542 + 9892) << "(GLshort) of 0.0331 and 0.6038 times 16383.5";
    EXPECT_EQ(a.at(5, 2), (std::array<int, 4>{returned(r), returned(g), returned(b), 255}));
    // MULT and ADD change the buffer alone; RETURN's value scales.
    a.accum(kMult, 0.5f);
    a.accum(kAdd, 0.25f);
    const int add = int(0.25f * 32767.0f);
    EXPECT_EQ(a.at(5, 2), (std::array<int, 4>{returned(r), returned(g), returned(b), 255}))
        << "the colour buffer is unchanged until RETURN";
    a.accum(kReturn, 2.0f);
    EXPECT_EQ(a.at(5, 2)[0], returned(int(float(r) * 0.5f) + add, 2.0f));
    EXPECT_EQ(a.at(5, 2)[1], returned(int(float(g) * 0.5f) + add, 2.0f));
}

TEST(Pixels, AccumulationOperationsKeepToTheScissorBoxAndReturnUnderTheColourMask) {
    // GL 2.1 §4.2.4: "Accumulation buffer operations apply identically to
    // every affected pixel"; Mesa's (accum.c) are the draw buffer's bounds
    // with the scissor box; RETURN writes "the color buffers currently
    // enabled for color writing", channel by channel as glColorMask allows.
    Accum a;
    a.fill(1.0f, 1.0f, 1.0f, 1.0f);
    a.accum(kLoad, 1.0f);
    a.fill(0.0f, 0.0f, 0.0f, 0.0f);
    a.s.call("glEnable", {Calls::u(GL_SCISSOR_TEST)});
    a.s.call("glScissor", {Calls::i(2), Calls::i(2), Calls::i(3), Calls::i(3)});
    a.s.call("glColorMask", {Calls::u(1), Calls::u(0), Calls::u(1), Calls::u(1)});
    a.accum(kReturn, 1.0f);
    EXPECT_EQ(a.at(3, 3), (std::array<int, 4>{255, 0, 255, 255}));
    EXPECT_EQ(a.at(1, 1), (std::array<int, 4>{0, 0, 0, 0})) << "outside the scissor box";
    EXPECT_EQ(a.at(5, 5), (std::array<int, 4>{0, 0, 0, 0})) << "outside the scissor box";
    // "If there is no accumulation buffer ... INVALID_OPERATION": a
    // framebuffer object has none, and glAccum then changes nothing.
    a.s.call("glGenFramebuffers", {Calls::i(1), Calls::arr(Calls::u(7))});
    a.s.call("glBindFramebuffer", {Calls::u(GL_FRAMEBUFFER), Calls::u(7)});
    a.accum(kReturn, 1.0f);
    const auto& errors = a.s.stats().gl_errors;
    ASSERT_TRUE(errors.count("glAccum: glAccum without an accumulation buffer"));
    EXPECT_EQ(errors.at("glAccum: glAccum without an accumulation buffer"), 1u);
}
