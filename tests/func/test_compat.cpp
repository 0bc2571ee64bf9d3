// The compatibility profile, lowered in the driver (issue 20): legacy vertex
// arrays and current attributes, the compatibility built-ins, matrix stacks,
// immediate mode, display lists, quads and polygons, and fixed-function
// vertex and fragment processing generated as programs. Each expected value
// is computed here from the GL 2.1 specification's formulas.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <tuple>

#include "support/gl_scene.hpp"

using namespace gpusim;
using test::Calls;

namespace {

constexpr uint32_t kVertexArray = 0x8074, kColorArray = 0x8076;
constexpr uint32_t kModelview = 0x1700, kProjection = 0x1701;
constexpr uint32_t kQuads = 0x0007, kPolygon = 0x0009;
constexpr uint32_t kLighting = 0x0B50, kLight0 = 0x4000;
constexpr uint32_t kFlat = 0x1D00;

std::vector<uint8_t> bytes_of(const std::vector<float>& v) {
    std::vector<uint8_t> b(v.size() * 4);
    std::memcpy(b.data(), v.data(), b.size());
    return b;
}

// A desktop compatibility context (EGL_OPENGL_API, no version asked: 1.0)
// drawing into an 8x8 RGBA32F target.
struct Compat {
    test::GlScene s{8, 8, 0, true};
    Compat() { s.float_target(); }
    void pointer(const char* fn, uint32_t array, int size, const std::vector<float>& data) {
        s.call("glEnableClientState", {Calls::u(array)});
        s.call(fn, {Calls::i(size), Calls::u(GL_FLOAT), Calls::i(0), Calls::blob(bytes_of(data))});
    }
    void call(const std::string& n, std::vector<trace::Value> a) { s.call(n, std::move(a)); }
    void f(const std::string& n, std::initializer_list<float> v) {
        std::vector<trace::Value> a;
        for (float x : v) a.push_back(Calls::f(x));
        s.call(n, std::move(a));
    }
    void fv(const std::string& n, uint32_t a0, uint32_t a1, const std::vector<float>& v) {
        s.call(n, {Calls::u(a0), Calls::u(a1), Calls::floats(v)});
    }
    // A quad over the window in immediate mode, one colour per vertex.
    void quad(const std::array<std::array<float, 3>, 4>& colours, float z = 0) {
        call("glBegin", {Calls::u(kQuads)});
        const float xy[4][2] = {{-1, -1}, {1, -1}, {1, 1}, {-1, 1}};
        for (int v = 0; v < 4; ++v) {
            f("glColor3f", {colours[v][0], colours[v][1], colours[v][2]});
            f("glVertex3f", {xy[v][0], xy[v][1], z});
        }
        call("glEnd", {});
    }
};

void expect_near(const func::RGBA& c, float r, float g, float b, float a, float tol = 1e-5f) {
    EXPECT_NEAR(c[0], r, tol);
    EXPECT_NEAR(c[1], g, tol);
    EXPECT_NEAR(c[2], b, tol);
    EXPECT_NEAR(c[3], a, tol);
}

const std::string kColourFs = "#version 110\nvoid main() { gl_FragColor = gl_Color; }\n";

}  // namespace

// GL 2.1 §2.8 (vertex arrays) and GLSL 1.20 §7.3 and §7.5: gl_Vertex and
// gl_Color read glVertexPointer's and glColorPointer's arrays, and
// gl_ModelViewProjectionMatrix is P * MV of the matrix stacks (§2.11.2:
// glOrtho and glTranslate multiply the current matrix on the right).
TEST(Compat, LegacyArraysAndTheMatrixStacksFeedTheBuiltIns) {
    Compat c;
    c.s.program(
        "#version 110\nvoid main() { gl_Position = gl_ModelViewProjectionMatrix * "
        "gl_Vertex; gl_FrontColor = gl_Color; }\n",
        kColourFs, {});
    c.call("glMatrixMode", {Calls::u(kProjection)});
    c.call("glLoadIdentity", {});
    // Window coordinates 0..8 in x and y: each pixel is one unit.
    c.s.call("glOrtho",
             {Calls::f(0), Calls::f(8), Calls::f(0), Calls::f(8), Calls::f(-1), Calls::f(1)});
    c.call("glMatrixMode", {Calls::u(kModelview)});
    c.f("glTranslatef", {4, 0, 0});
    // A rectangle over x 0..4, y 0..8 before the translation: x 4..8 after.
    c.pointer("glVertexPointer", kVertexArray, 2, {0, 0, 4, 0, 0, 8, 4, 8});
    c.pointer("glColorPointer", kColorArray, 4,
              {0.25f, 0.5f, 0.75f, 1, 0.25f, 0.5f, 0.75f, 1, 0.25f, 0.5f, 0.75f, 1, 0.25f, 0.5f,
               0.75f, 1});
    c.s.draw_arrays(GL_TRIANGLE_STRIP, 0, 4);
    EXPECT_TRUE(c.s.stats().gl_errors.empty());
    expect_near(c.s.pixel(6, 3), 0.25f, 0.5f, 0.75f, 1);
    expect_near(c.s.pixel(1, 3), 0, 0, 0, 0);  // left of the translated rectangle
    // glPushMatrix/glPopMatrix restore the translation: the same draw again
    // without it covers x 0..4.
    c.call("glPushMatrix", {});
    c.call("glLoadIdentity", {});
    c.call("glPopMatrix", {});
    c.call("glLoadIdentity", {});
    c.s.draw_arrays(GL_TRIANGLE_STRIP, 0, 4);
    expect_near(c.s.pixel(1, 3), 0.25f, 0.5f, 0.75f, 1);
}

// GL 2.1 §2.7: with the colour array disabled, gl_Color is the current
// colour; glColor4ub's components are normalized (Table 2.9: c / 255).
// §2.14.6: vertex colours are clamped to [0, 1] (GL_CLAMP_VERTEX_COLOR).
TEST(Compat, CurrentValuesAreNormalizedAndColoursClamped) {
    Compat c;
    c.s.program(
        "#version 110\nvoid main() { gl_Position = gl_Vertex; gl_FrontColor = gl_Color * "
        "vec4(1.0, 1.0, 4.0, 1.0); }\n",
        kColourFs, {});
    c.s.call("glColor4ub", {Calls::u(51), Calls::u(102), Calls::u(153), Calls::u(255)});
    c.pointer("glVertexPointer", kVertexArray, 2, {-1, -1, 1, -1, -1, 1, 1, 1});
    c.s.draw_arrays(GL_TRIANGLE_STRIP, 0, 4);
    expect_near(c.s.pixel(4, 4), 51 / 255.0f, 102 / 255.0f, 1.0f /* 4 * 0.6, clamped */, 1);
}

// GL 2.1 §2.6 (glBegin/glEnd) and Table 2.12: a quadrilateral's provoking
// vertex is its last, so with flat shading (§2.14.7) the whole quad takes
// vertex 4's colour. Fixed-function processing draws it (no program).
TEST(Compat, ImmediateModeQuadsTakeTheLastVertexColourWhenFlat) {
    Compat c;
    c.call("glShadeModel", {Calls::u(kFlat)});
    c.quad({{{1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {0.5f, 0.25f, 0.125f}}});
    EXPECT_TRUE(c.s.stats().gl_errors.empty());
    for (auto [x, y] : {std::pair{1u, 1u}, {6u, 1u}, {6u, 6u}, {1u, 6u}})
        expect_near(c.s.pixel(x, y), 0.5f, 0.25f, 0.125f, 1);
}

// GL 2.1 Table 2.12: a polygon's provoking vertex is its first.
TEST(Compat, PolygonsTakeTheFirstVertexColourWhenFlat) {
    Compat c;
    c.call("glShadeModel", {Calls::u(kFlat)});
    c.call("glBegin", {Calls::u(kPolygon)});
    const float xy[5][2] = {{-1, -1}, {1, -1}, {1, 0.5f}, {0, 1}, {-1, 0.5f}};
    for (int v = 0; v < 5; ++v) {
        c.f("glColor3f", {v == 0 ? 0.75f : 0.0f, 0.25f * float(v), 0});
        c.f("glVertex2f", {xy[v][0], xy[v][1]});
    }
    c.call("glEnd", {});
    expect_near(c.s.pixel(1, 1), 0.75f, 0, 0, 1);
    expect_near(c.s.pixel(6, 5), 0.75f, 0, 0, 1);
}

// GL 2.1 §5.4: a display list replays the commands compiled into it, and a
// list may call another; GL_COMPILE does not execute them while compiling.
TEST(Compat, DisplayListsReplayTheirCommandsNested) {
    Compat c;
    c.call("glClear", {Calls::u(GL_COLOR_BUFFER_BIT)});
    c.s.call("glGenLists", {Calls::i(2)}, Calls::u(1));
    c.call("glNewList", {Calls::u(2), Calls::u(0x1300 /* GL_COMPILE */)});
    c.quad({{{0.25f, 0.5f, 1}, {0.25f, 0.5f, 1}, {0.25f, 0.5f, 1}, {0.25f, 0.5f, 1}}});
    c.call("glEndList", {});
    c.call("glNewList", {Calls::u(1), Calls::u(0x1300)});
    c.f("glScalef", {0.5f, 1, 1});  // compiled too: the left and right halves are not drawn
    c.call("glCallList", {Calls::u(2)});
    c.call("glEndList", {});
    expect_near(c.s.pixel(4, 4), 0, 0, 0, 0);  // nothing drawn while compiling
    c.call("glCallList", {Calls::u(1)});
    expect_near(c.s.pixel(4, 4), 0.25f, 0.5f, 1, 1);
    expect_near(c.s.pixel(0, 4), 0, 0, 0, 0);
}

// GL 2.1 §2.14.1, fixed-function lighting with one infinite light, no
// specular material: c = e_cm + a_cm * a_cs + a_cm * a_cl + (n . L) d_cm d_cl,
// alpha d_cm's. The light's position is transformed by the modelview
// matrix when given (§2.14.2): here a 90-degree rotation about y turns
// (1, 0, 0) into (0, 0, -1), so a normal (0, 0, -1) faces it fully.
TEST(Compat, FixedFunctionLightingFollowsTheLightingEquation) {
    Compat c;
    c.call("glEnable", {Calls::u(kLighting)});
    c.call("glEnable", {Calls::u(kLight0)});
    c.call("glMatrixMode", {Calls::u(kModelview)});
    c.f("glRotatef", {90, 0, 1, 0});
    c.fv("glLightfv", kLight0, 0x1203 /* GL_POSITION */, {1, 0, 0, 0});
    c.call("glLoadIdentity", {});
    c.fv("glLightfv", kLight0, 0x1200 /* GL_AMBIENT */, {0.1f, 0.2f, 0.3f, 1});
    c.fv("glLightfv", kLight0, 0x1201 /* GL_DIFFUSE */, {0.5f, 0.5f, 0.5f, 1});
    c.fv("glMaterialfv", 0x0408 /* GL_FRONT_AND_BACK */, 0x1201, {0.8f, 0.4f, 0.2f, 0.5f});
    c.fv("glMaterialfv", 0x0408, 0x1200, {0.5f, 0.5f, 0.5f, 1});
    c.s.call("glLightModelfv",
             {Calls::u(0x0B53 /* GL_LIGHT_MODEL_AMBIENT */), Calls::floats({0.2f, 0.2f, 0.2f, 1})});
    // A normal 45 degrees off the light: n . L = cos 45.
    const float k = std::sqrt(0.5f);
    c.f("glNormal3f", {k, 0, -k});
    c.quad({{{1, 1, 1}, {1, 1, 1}, {1, 1, 1}, {1, 1, 1}}});
    EXPECT_TRUE(c.s.stats().gl_errors.empty());
    const float d[3] = {0.8f, 0.4f, 0.2f}, la[3] = {0.1f, 0.2f, 0.3f};
    float want[3];
    for (int i = 0; i < 3; ++i) want[i] = 0.5f * 0.2f + 0.5f * la[i] + k * d[i] * 0.5f;
    expect_near(c.s.pixel(4, 4), want[0], want[1], want[2], 0.5f);
}

// The generated vertex program is invariant with a user shader that
// computes the same with the built-ins (issue 20: each generated program is
// checked against the built-in it replaces): a program with only a
// fragment shader takes fixed-function vertex processing, and draws what
// "gl_Position = ftransform(); gl_FrontColor = gl_Color" draws.
TEST(Compat, FixedFunctionVertexProcessingMatchesFtransform) {
    auto draw = [](bool user_vs) {
        Compat c;
        if (user_vs)
            c.s.program(
                "#version 110\nvoid main() { gl_Position = ftransform(); gl_FrontColor = "
                "gl_Color; }\n",
                kColourFs, {});
        else
            c.s.program({{GL_FRAGMENT_SHADER, kColourFs}}, {});
        c.call("glMatrixMode", {Calls::u(kProjection)});
        c.s.call("glFrustum",
                 {Calls::f(-1), Calls::f(1), Calls::f(-1), Calls::f(1), Calls::f(1), Calls::f(10)});
        c.call("glMatrixMode", {Calls::u(kModelview)});
        c.f("glTranslatef", {0, 0, -3});
        c.f("glRotatef", {30, 1, 1, 0});
        c.call("glBegin", {Calls::u(GL_TRIANGLES)});
        const float v[3][3] = {{-2, -2, 0}, {2, -1, 0.5f}, {0, 2, -0.5f}};
        for (int i = 0; i < 3; ++i) {
            c.f("glColor3f", {float(i == 0), float(i == 1), float(i == 2)});
            c.f("glVertex3f", {v[i][0], v[i][1], v[i][2]});
        }
        c.call("glEnd", {});
        std::vector<func::RGBA> px;
        for (uint32_t y = 0; y < 8; ++y)
            for (uint32_t x = 0; x < 8; ++x) px.push_back(c.s.pixel(x, y));
        return px;
    };
    const auto a = draw(true), b = draw(false);
    size_t covered = 0;
    for (size_t i = 0; i < a.size(); ++i) {
        EXPECT_EQ(a[i], b[i]) << "pixel " << i;
        covered += a[i][3] != 0;
    }
    EXPECT_GT(covered, 10u);
}

// GL 2.1 §3.8.13, Table 3.22: GL_MODULATE multiplies the fragment's colour
// by the texel (an RGBA texture: C = Cf Ct, A = Af At), GL_REPLACE takes
// the texel; §3.10: linear fog f = (end - c) / (end - start) with c = |z_e|,
// C = f Cr + (1 - f) Cf.
TEST(Compat, TextureEnvironmentsAndFogFollowTheirTables) {
    auto draw = [](uint32_t mode, bool fog) {
        Compat c;
        c.s.call("glGenTextures", {Calls::i(1), Calls::arr(Calls::u(5))});
        c.s.call("glBindTexture", {Calls::u(GL_TEXTURE_2D), Calls::u(5)});
        c.s.call("glTexParameteri",
                 {Calls::u(GL_TEXTURE_2D), Calls::u(GL_TEXTURE_MIN_FILTER), Calls::i(GL_NEAREST)});
        const std::vector<uint8_t> texel{255, 128, 0, 128};
        c.s.call("glTexImage2D",
                 {Calls::u(GL_TEXTURE_2D), Calls::i(0), Calls::u(GL_RGBA), Calls::i(1), Calls::i(1),
                  Calls::i(0), Calls::u(GL_RGBA), Calls::u(GL_UNSIGNED_BYTE), Calls::blob(texel)});
        c.call("glEnable", {Calls::u(GL_TEXTURE_2D)});
        c.s.call("glTexEnvi", {Calls::u(0x2300 /* GL_TEXTURE_ENV */),
                               Calls::u(0x2200 /* GL_TEXTURE_ENV_MODE */), Calls::i(mode)});
        if (fog) {
            c.call("glEnable", {Calls::u(0x0B60 /* GL_FOG */)});
            c.s.call("glFogi",
                     {Calls::u(0x0B65 /* GL_FOG_MODE */), Calls::i(0x2601 /* GL_LINEAR */)});
            c.s.call("glFogf", {Calls::u(0x0B63 /* GL_FOG_START */), Calls::f(0)});
            c.s.call("glFogf", {Calls::u(0x0B64 /* GL_FOG_END */), Calls::f(2)});
            c.s.call("glFogfv", {Calls::u(0x0B66 /* GL_FOG_COLOR */), Calls::floats({0, 0, 1, 1})});
            c.f("glTranslatef", {0, 0, -0.5f});  // z_e = -0.5: f = 0.75
        }
        c.call("glBegin", {Calls::u(kQuads)});
        const float xy[4][2] = {{-1, -1}, {1, -1}, {1, 1}, {-1, 1}};
        for (int v = 0; v < 4; ++v) {
            c.f("glColor4f", {0.5f, 0.5f, 1, 0.5f});
            c.f("glTexCoord2f", {0.5f, 0.5f});
            c.f("glVertex2f", {xy[v][0], xy[v][1]});
        }
        c.call("glEnd", {});
        EXPECT_TRUE(c.s.stats().gl_errors.empty());
        return c.s.pixel(4, 4);
    };
    const float t[4] = {1, 128 / 255.0f, 0, 128 / 255.0f}, cf[4] = {0.5f, 0.5f, 1, 0.5f};
    expect_near(draw(0x2100 /* GL_MODULATE */, false), cf[0] * t[0], cf[1] * t[1], cf[2] * t[2],
                cf[3] * t[3]);
    expect_near(draw(0x1E01 /* GL_REPLACE */, false), t[0], t[1], t[2], t[3]);
    const float f = 0.75f;
    expect_near(draw(0x1E01, true), f * t[0], f * t[1], f * t[2] + (1 - f), t[3]);
}

// GL 2.1 §2.12: a user clip plane is given in object coordinates and
// transformed by the inverse modelview matrix; a vertex shader's
// gl_ClipVertex is clipped against it in eye coordinates.
TEST(Compat, ClipVertexIsClippedByTheEyeSpacePlane) {
    Compat c;
    c.s.program(
        "#version 110\nvoid main() { gl_Position = gl_Vertex; gl_ClipVertex = "
        "gl_ModelViewMatrix * gl_Vertex; gl_FrontColor = vec4(1.0); }\n",
        kColourFs, {});
    c.f("glTranslatef", {0.5f, 0, 0});
    // x >= 0 in object space is x >= 0.5 in eye space (the translated plane).
    c.s.call("glClipPlane", {Calls::u(0x3000), Calls::floats({1, 0, 0, 0})});
    c.call("glLoadIdentity", {});
    c.call("glEnable", {Calls::u(0x3000 /* GL_CLIP_PLANE0 */)});
    c.pointer("glVertexPointer", kVertexArray, 2, {-1, -1, 1, -1, -1, 1, 1, 1});
    c.s.draw_arrays(GL_TRIANGLE_STRIP, 0, 4);
    // gl_ClipVertex = MV * v = v here; the plane in eye space is x - 0.5 >= 0:
    // window x 6 (NDC 0.625) is kept, x 5 (NDC 0.375) is clipped.
    expect_near(c.s.pixel(6, 4), 1, 1, 1, 1);
    expect_near(c.s.pixel(5, 4), 0, 0, 0, 0);
}

// GL 2.1 §3.8.13's alpha test, lowered into the generated fragment program:
// GL_GREATER 0.5 discards a fragment of alpha 0.25 and keeps one of 0.75.
TEST(Compat, AlphaTestDiscardsFragments) {
    for (float alpha : {0.25f, 0.75f}) {
        Compat c;
        c.call("glEnable", {Calls::u(0x0BC0 /* GL_ALPHA_TEST */)});
        c.s.call("glAlphaFunc", {Calls::u(GL_GREATER), Calls::f(0.5f)});
        c.call("glBegin", {Calls::u(kQuads)});
        const float xy[4][2] = {{-1, -1}, {1, -1}, {1, 1}, {-1, 1}};
        for (int v = 0; v < 4; ++v) {
            c.f("glColor4f", {1, 1, 1, alpha});
            c.f("glVertex2f", {xy[v][0], xy[v][1]});
        }
        c.call("glEnd", {});
        expect_near(c.s.pixel(4, 4), alpha > 0.5f ? 1 : 0, alpha > 0.5f ? 1 : 0,
                    alpha > 0.5f ? 1 : 0, alpha > 0.5f ? alpha : 0);
    }
}

// GL 4.6 §14.4: with GL_PROGRAM_POINT_SIZE off, a point is glPointSize's
// size; a non-antialiased point of size 3 at a pixel centre covers the 3x3
// pixels around it (§14.4.1: the square of side 3 centred on the point).
TEST(Compat, PointsTakeThePointSizeState) {
    Compat c;
    c.s.program(
        "#version 110\nvoid main() { gl_Position = gl_Vertex; gl_FrontColor = vec4(1.0); }\n",
        kColourFs, {});
    c.s.call("glPointSize", {Calls::f(3)});
    // The centre of pixel (4, 4) of 8: NDC (4.5 / 4 - 1).
    c.pointer("glVertexPointer", kVertexArray, 2, {0.125f, 0.125f});
    c.s.draw_arrays(GL_POINTS, 0, 1);
    uint32_t covered = 0;
    for (uint32_t y = 0; y < 8; ++y)
        for (uint32_t x = 0; x < 8; ++x) {
            const bool in = x >= 3 && x <= 5 && y >= 3 && y <= 5;
            EXPECT_EQ(c.s.pixel(x, y)[0], in ? 1.0f : 0.0f) << x << "," << y;
            covered += c.s.pixel(x, y)[0] != 0;
        }
    EXPECT_EQ(covered, 9u);
}

// GLSL 1.50 §7.1 (compatibility profile): a geometry shader writes the
// colour varyings and gl_ClipVertex of each vertex it emits, and they are
// clamped and clipped as a vertex shader's are (GL 3.2 compatibility
// §2.14.6, §2.12): here gl_FrontColor (2, 0.5, -1, 1) is drawn (1, 0.5, 0,
// 1), and gl_ClipVertex's x against the plane x >= 0.25 keeps the right side.
TEST(Compat, GeometryShadersWriteTheColourVaryingsAndTheClipVertex) {
    Compat c;
    c.s.program({{GL_VERTEX_SHADER,
                  "#version 150 compatibility\nvoid main() { gl_Position = gl_Vertex; }\n"},
                 {0x8DD9 /* GL_GEOMETRY_SHADER */,
                  "#version 150 compatibility\nlayout(triangles) in;\n"
                  "layout(triangle_strip, max_vertices = 3) out;\nvoid main() {\n"
                  "  for (int i = 0; i < 3; i++) {\n"
                  "    gl_Position = gl_in[i].gl_Position;\n"
                  "    gl_ClipVertex = gl_in[i].gl_Position;\n"
                  "    gl_FrontColor = vec4(2.0, 0.5, -1.0, 1.0);\n"
                  "    EmitVertex();\n  }\n}\n"},
                 {GL_FRAGMENT_SHADER, kColourFs}},
                {});
    c.s.call("glClipPlane", {Calls::u(0x3000), Calls::floats({1, 0, 0, -0.25f})});
    c.call("glEnable", {Calls::u(0x3000 /* GL_CLIP_PLANE0 */)});
    c.pointer("glVertexPointer", kVertexArray, 2, {-1, -1, 1, -1, -1, 1, 1, 1});
    c.s.draw_arrays(GL_TRIANGLE_STRIP, 0, 4);
    EXPECT_TRUE(c.s.stats().gl_errors.empty());
    // NDC x 0.25 is window x 5: pixel 6 (NDC 0.625) is kept, pixel 4 (0.125) clipped.
    expect_near(c.s.pixel(6, 4), 1, 0.5f, 0, 1);
    expect_near(c.s.pixel(4, 4), 0, 0, 0, 0);
}

// GL 4.6 §8.5: glTexImage1D defines a one-row image, which a sampler1D
// reads by s alone (nearest filtering: texel floor(s * width)).
TEST(Compat, OneDimensionalTexturesAreSampledByS) {
    Compat c;
    c.s.program({{GL_FRAGMENT_SHADER,
                  "#version 110\nuniform sampler1D t;\nvoid main() { gl_FragColor = "
                  "texture1D(t, gl_TexCoord[0].x); }\n"}},
                {});
    c.s.call("glGenTextures", {Calls::i(1), Calls::arr(Calls::u(5))});
    c.s.call("glBindTexture", {Calls::u(0x0DE0 /* GL_TEXTURE_1D */), Calls::u(5)});
    for (uint32_t p : {GL_TEXTURE_MIN_FILTER, GL_TEXTURE_MAG_FILTER})
        c.s.call("glTexParameteri", {Calls::u(0x0DE0), Calls::u(p), Calls::i(GL_NEAREST)});
    c.s.call("glTexImage1D",
             {Calls::u(0x0DE0), Calls::i(0), Calls::u(GL_RGBA), Calls::i(4), Calls::i(0),
              Calls::u(GL_RGBA), Calls::u(GL_FLOAT),
              Calls::blob(bytes_of({1, 0, 0, 1, 0, 1, 0, 1, 0, 0, 1, 1, 1, 1, 1, 1}))});
    c.call("glBegin", {Calls::u(kQuads)});
    const float xy[4][2] = {{-1, -1}, {1, -1}, {1, 1}, {-1, 1}};
    for (int v = 0; v < 4; ++v) {
        c.f("glTexCoord2f", {(xy[v][0] + 1) / 2, 0});
        c.f("glVertex2f", {xy[v][0], xy[v][1]});
    }
    c.call("glEnd", {});
    EXPECT_TRUE(c.s.stats().gl_errors.empty());
    // Pixel x's centre is s = (x + 0.5) / 8: texels 0, 0, 1, 1, 2, 2, 3, 3.
    const float want[4][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {1, 1, 1}};
    for (uint32_t x = 0; x < 8; ++x)
        expect_near(c.s.pixel(x, 4), want[x / 2][0], want[x / 2][1], want[x / 2][2], 1);
}

// GLSL 1.20 §6.1: "A shader can redefine built-in functions. If a built-in
// function is redeclared in a shader (i.e. a prototype is visible) before a
// call to it, then the linker will only attempt to resolve that call within
// the set of shaders that are linked with it." A call before the
// redefinition is the built-in's; after it, the redefined overload is the
// shader's and the other overloads are still the built-in's.
TEST(Compat, RedefinedBuiltInsTakeEffectWhereTheyAreVisible) {
    Compat c;
    c.s.program({{GL_FRAGMENT_SHADER,
                  "#version 110\n"
                  "float early() { return abs(-0.125); }\n"
                  "float abs(float x) { return 0.5; }\n"
                  "void main() { vec2 v = abs(vec2(-1.0, -0.25)); gl_FragColor = vec4(early(), "
                  "abs(-3.0), v); }\n"}},
                {});
    c.quad({{{1, 1, 1}, {1, 1, 1}, {1, 1, 1}, {1, 1, 1}}});
    EXPECT_TRUE(c.s.stats().gl_errors.empty());
    expect_near(c.s.pixel(4, 4), 0.125f, 0.5f, 1.0f, 0.25f);
}

// GL 2.1 §2.11.4: texture coordinate generation. GL_OBJECT_LINEAR gives
// g = p1 x_o + p2 y_o + p3 z_o + p4 w_o; GL_EYE_LINEAR the same with the eye
// coordinates and the plane (p1' p2' p3' p4') = (p1 p2 p3 p4) M^-1, M the
// modelview matrix when glTexGen was called. The generated vertex stage
// feeds a user fragment shader that shows gl_TexCoord[0].
TEST(Compat, TexgenFollowsTheObjectAndEyePlanes) {
    auto draw = [](uint32_t mode) {
        Compat c;
        c.s.program({{GL_FRAGMENT_SHADER,
                      "#version 110\nvoid main() { gl_FragColor = gl_TexCoord[0]; }\n"}},
                    {});
        c.call("glMatrixMode", {Calls::u(kModelview)});
        c.f("glTranslatef", {-1, 0, 0});  // M^-1 is a translation by +1
        c.s.call("glTexGeni",
                 {Calls::u(0x2000 /* GL_S */), Calls::u(0x2500 /* GL_TEXTURE_GEN_MODE */),
                  Calls::i(int32_t(mode))});
        c.fv("glTexGenfv", 0x2000, 0x2501 /* GL_OBJECT_PLANE */, {0.5f, 0, 0, 0.5f});
        c.fv("glTexGenfv", 0x2000, 0x2502 /* GL_EYE_PLANE */, {0.5f, 0, 0, 0.5f});
        c.call("glLoadIdentity", {});
        c.call("glEnable", {Calls::u(0x0C60 /* GL_TEXTURE_GEN_S */)});
        c.quad({{{1, 1, 1}, {1, 1, 1}, {1, 1, 1}, {1, 1, 1}}});
        EXPECT_TRUE(c.s.stats().gl_errors.empty());
        return std::array<float, 2>{c.s.pixel(1, 4)[0], c.s.pixel(6, 4)[0]};
    };
    // Pixel centres 1 and 6 of 8 are at x = -0.625 and 0.625.
    const auto object = draw(0x2401 /* GL_OBJECT_LINEAR */);
    EXPECT_NEAR(object[0], 0.5f * -0.625f + 0.5f, 1e-6);
    EXPECT_NEAR(object[1], 0.5f * 0.625f + 0.5f, 1e-6);
    // (0.5, 0, 0, 0.5) M^-1 = (0.5, 0, 0, 0.5 * 1 + 0.5).
    const auto eye = draw(0x2400 /* GL_EYE_LINEAR */);
    EXPECT_NEAR(eye[0], 0.5f * -0.625f + 1.0f, 1e-6);
    EXPECT_NEAR(eye[1], 0.5f * 0.625f + 1.0f, 1e-6);
}

// GL 2.1 §3.8.13, Tables 3.23 and 3.24: GL_COMBINE. GL_INTERPOLATE is
// Arg0 Arg2 + Arg1 (1 - Arg2), scaled by GL_RGB_SCALE and clamped;
// GL_DOT3_RGB is 4 ((Arg0r - 0.5)(Arg1r - 0.5) + (Arg0g - 0.5)(Arg1g - 0.5)
// + (Arg0b - 0.5)(Arg1b - 0.5)) in each of r, g and b; GL_REPLACE takes Arg0.
TEST(Compat, CombineTextureEnvironmentsFollowTheirFunctions) {
    auto draw = [](uint32_t rgb_function, float rgb_scale) {
        Compat c;
        c.s.call("glGenTextures", {Calls::i(1), Calls::arr(Calls::u(5))});
        c.s.call("glBindTexture", {Calls::u(GL_TEXTURE_2D), Calls::u(5)});
        c.s.call("glTexParameteri",
                 {Calls::u(GL_TEXTURE_2D), Calls::u(GL_TEXTURE_MIN_FILTER), Calls::i(GL_NEAREST)});
        const std::vector<uint8_t> texel{255, 128, 0, 128};
        c.s.call("glTexImage2D",
                 {Calls::u(GL_TEXTURE_2D), Calls::i(0), Calls::u(GL_RGBA), Calls::i(1), Calls::i(1),
                  Calls::i(0), Calls::u(GL_RGBA), Calls::u(GL_UNSIGNED_BYTE), Calls::blob(texel)});
        c.call("glEnable", {Calls::u(GL_TEXTURE_2D)});
        auto env = [&](uint32_t pname, int32_t v) {
            c.s.call("glTexEnvi", {Calls::u(0x2300), Calls::u(pname), Calls::i(v)});
        };
        env(0x2200 /* GL_TEXTURE_ENV_MODE */, 0x8570 /* GL_COMBINE */);
        env(0x8571 /* GL_COMBINE_RGB */, int32_t(rgb_function));
        env(0x8580 /* GL_SOURCE0_RGB */, 0x1702 /* GL_TEXTURE */);
        env(0x8581 /* GL_SOURCE1_RGB */, 0x8577 /* GL_PRIMARY_COLOR */);
        env(0x8582 /* GL_SOURCE2_RGB */, 0x8576 /* GL_CONSTANT */);
        env(0x8592 /* GL_OPERAND2_RGB */, 0x0302 /* GL_SRC_ALPHA */);
        env(0x8572 /* GL_COMBINE_ALPHA */, 0x1E01 /* GL_REPLACE */);
        env(0x8588 /* GL_SOURCE0_ALPHA */, 0x8577 /* GL_PRIMARY_COLOR */);
        c.s.call("glTexEnvf",
                 {Calls::u(0x2300), Calls::u(0x8573 /* GL_RGB_SCALE */), Calls::f(rgb_scale)});
        c.fv("glTexEnvfv", 0x2300, 0x2201 /* GL_TEXTURE_ENV_COLOR */, {0, 0, 0, 0.25f});
        c.call("glBegin", {Calls::u(kQuads)});
        const float xy[4][2] = {{-1, -1}, {1, -1}, {1, 1}, {-1, 1}};
        for (int v = 0; v < 4; ++v) {
            c.f("glColor4f", {0.2f, 0.6f, 1, 0.75f});
            c.f("glTexCoord2f", {0.5f, 0.5f});
            c.f("glVertex2f", {xy[v][0], xy[v][1]});
        }
        c.call("glEnd", {});
        EXPECT_TRUE(c.s.stats().gl_errors.empty());
        return c.s.pixel(4, 4);
    };
    const float t[3] = {1, 128 / 255.0f, 0}, cf[3] = {0.2f, 0.6f, 1};
    float want[3];
    for (int i = 0; i < 3; ++i) want[i] = t[i] * 0.25f + cf[i] * 0.75f;
    expect_near(draw(0x8575 /* GL_INTERPOLATE */, 1), want[0], want[1], want[2], 0.75f);
    expect_near(draw(0x8575, 2), std::min(2 * want[0], 1.0f), std::min(2 * want[1], 1.0f),
                std::min(2 * want[2], 1.0f), 0.75f);
    float dot = 0;
    for (int i = 0; i < 3; ++i) dot += (t[i] - 0.5f) * (cf[i] - 0.5f);
    dot = std::clamp(4 * dot, 0.0f, 1.0f);
    expect_near(draw(0x86AE /* GL_DOT3_RGB */, 1), dot, dot, dot, 0.75f);
}

// GL 2.1 §2.14.1: with GL_LIGHT_MODEL_TWO_SIDE a back-facing polygon takes
// the back colour, lit with the back material and the normal negated;
// without it, the front colour (here n . L < 0: no diffuse term, black).
TEST(Compat, TwoSidedLightingLightsBackFacesWithTheBackMaterial) {
    auto draw = [](bool two_side, bool back_facing) {
        Compat c;
        c.call("glEnable", {Calls::u(kLighting)});
        c.call("glEnable", {Calls::u(kLight0)});
        c.fv("glLightfv", kLight0, 0x1203 /* GL_POSITION */, {0, 0, 1, 0});
        c.s.call("glLightModelfv",
                 {Calls::u(0x0B53 /* GL_LIGHT_MODEL_AMBIENT */), Calls::floats({0, 0, 0, 1})});
        c.s.call("glLightModeli",
                 {Calls::u(0x0B52 /* GL_LIGHT_MODEL_TWO_SIDE */), Calls::i(two_side ? 1 : 0)});
        c.fv("glMaterialfv", 0x0408 /* GL_FRONT_AND_BACK */, 0x1200 /* GL_AMBIENT */, {0, 0, 0, 1});
        c.fv("glMaterialfv", 0x0404 /* GL_FRONT */, 0x1201 /* GL_DIFFUSE */, {1, 0, 0, 1});
        c.fv("glMaterialfv", 0x0405 /* GL_BACK */, 0x1201, {0, 0, 1, 0.5f});
        // The normal faces the light on the polygon's front side.
        c.f("glNormal3f", {0, 0, back_facing ? -1.0f : 1.0f});
        c.call("glBegin", {Calls::u(kQuads)});
        const float xy[4][2] = {{-1, -1}, {1, -1}, {1, 1}, {-1, 1}};
        for (int v = 0; v < 4; ++v) {
            const int k = back_facing ? 3 - v : v;  // clockwise: back-facing
            c.f("glVertex2f", {xy[k][0], xy[k][1]});
        }
        c.call("glEnd", {});
        EXPECT_TRUE(c.s.stats().gl_errors.empty());
        return c.s.pixel(4, 4);
    };
    expect_near(draw(true, false), 1, 0, 0, 1);
    expect_near(draw(true, true), 0, 0, 1, 0.5f);
    expect_near(draw(false, true), 0, 0, 0, 1);
}

// GL 2.1 §3.8.8 (GL 4.6 §8.14.1): lambda' = log2(rho) + clamp(bias_texobj +
// bias_texunit + bias_shader). Two texels over eight pixels magnify
// (lambda = -2); a total bias of 3 makes it 1, a minification that
// GL_NEAREST_MIPMAP_NEAREST reads from level 1. The texture object's and
// the sampler object's GL_TEXTURE_LOD_BIAS and the texture unit's
// (GL_TEXTURE_FILTER_CONTROL) add.
TEST(Compat, LodBiasesOfTheTextureTheSamplerAndTheUnitAdd) {
    auto draw = [](float texture_bias, float unit_bias, float sampler_bias) {
        Compat c;
        c.s.call("glGenTextures", {Calls::i(1), Calls::arr(Calls::u(5))});
        c.s.call("glBindTexture", {Calls::u(GL_TEXTURE_2D), Calls::u(5)});
        c.s.call("glTexParameteri", {Calls::u(GL_TEXTURE_2D), Calls::u(GL_TEXTURE_MIN_FILTER),
                                     Calls::i(GL_NEAREST_MIPMAP_NEAREST)});
        c.s.call("glTexParameteri",
                 {Calls::u(GL_TEXTURE_2D), Calls::u(GL_TEXTURE_MAG_FILTER), Calls::i(GL_NEAREST)});
        c.s.call("glTexParameterf",
                 {Calls::u(GL_TEXTURE_2D), Calls::u(0x8501 /* GL_TEXTURE_LOD_BIAS */),
                  Calls::f(texture_bias)});
        const std::vector<uint8_t> red(2 * 2 * 4, 0), green{0, 255, 0, 255};
        std::vector<uint8_t> level0 = red;
        for (size_t i = 0; i < level0.size(); i += 4) level0[i] = level0[i + 3] = 255;
        for (int level = 0; level < 2; ++level)
            c.s.call("glTexImage2D",
                     {Calls::u(GL_TEXTURE_2D), Calls::i(level), Calls::u(GL_RGBA),
                      Calls::i(2 >> level), Calls::i(2 >> level), Calls::i(0), Calls::u(GL_RGBA),
                      Calls::u(GL_UNSIGNED_BYTE), Calls::blob(level ? green : level0)});
        if (sampler_bias != 0) {
            c.s.call("glGenSamplers", {Calls::i(1), Calls::arr(Calls::u(7))});
            c.s.call("glSamplerParameteri", {Calls::u(7), Calls::u(GL_TEXTURE_MIN_FILTER),
                                             Calls::i(GL_NEAREST_MIPMAP_NEAREST)});
            c.s.call("glSamplerParameterf",
                     {Calls::u(7), Calls::u(0x8501), Calls::f(sampler_bias)});
            c.s.call("glBindSampler", {Calls::u(0), Calls::u(7)});
        }
        c.s.call("glTexEnvf", {Calls::u(0x8500 /* GL_TEXTURE_FILTER_CONTROL */), Calls::u(0x8501),
                               Calls::f(unit_bias)});
        c.call("glEnable", {Calls::u(GL_TEXTURE_2D)});
        c.s.call("glTexEnvi",
                 {Calls::u(0x2300), Calls::u(0x2200), Calls::i(0x1E01 /* GL_REPLACE */)});
        c.call("glBegin", {Calls::u(kQuads)});
        const float xy[4][2] = {{-1, -1}, {1, -1}, {1, 1}, {-1, 1}};
        for (int v = 0; v < 4; ++v) {
            c.f("glTexCoord2f", {(xy[v][0] + 1) / 2, (xy[v][1] + 1) / 2});
            c.f("glVertex2f", {xy[v][0], xy[v][1]});
        }
        c.call("glEnd", {});
        EXPECT_TRUE(c.s.stats().gl_errors.empty());
        return c.s.pixel(3, 3);
    };
    expect_near(draw(0, 0, 0), 1, 0, 0, 1);
    expect_near(draw(3, 0, 0), 0, 1, 0, 1);
    expect_near(draw(1.5f, 0, 0), 1, 0, 0, 1);  // lambda -0.5: still magnified
    expect_near(draw(1.5f, 1.5f, 0), 0, 1, 0, 1);
    expect_near(draw(0, 0, 3), 0, 1, 0, 1);  // the sampler object's state replaces the texture's
}

// GLSL 1.10 §7.5 (GLSL 4.60 §7.4): gl_DepthRange is the window depth range
// glDepthRange sets, with diff = far - near.
TEST(Compat, DepthRangeIsTheBuiltInUniform) {
    Compat c;
    c.s.program("#version 110\nvoid main() { gl_Position = gl_Vertex; }\n",
                "#version 110\nvoid main() { gl_FragColor = vec4(gl_DepthRange.near, "
                "gl_DepthRange.far, gl_DepthRange.diff, 1.0); }\n",
                {});
    c.s.call("glDepthRange", {Calls::f(0.25f), Calls::f(0.75f)});
    c.pointer("glVertexPointer", kVertexArray, 2, {-1, -1, 1, -1, -1, 1, 1, 1});
    c.s.draw_arrays(GL_TRIANGLE_STRIP, 0, 4);
    EXPECT_TRUE(c.s.stats().gl_errors.empty());
    expect_near(c.s.pixel(4, 4), 0.25f, 0.75f, 0.5f, 1);
}

// GLSL 1.50 §7.1 (compatibility profile): the colour, texture-coordinate
// and clip-vertex varyings are gl_PerVertex members that a geometry shader
// reads per vertex from gl_in[], and a redeclared block may list them. A
// `varying` of a geometry shader is one of its outputs. Here the vertex
// shader writes gl_FrontColor, gl_TexCoord[1] and gl_ClipVertex; the
// geometry shader emits gl_in[i].gl_FrontColor * gl_in[i].gl_TexCoord[1].x
// and clips by gl_in[i].gl_ClipVertex against x >= 0.25.
TEST(Compat, GeometryShadersReadTheCompatibilityVaryingsPerVertex) {
    Compat c;
    c.s.program(
        {{GL_VERTEX_SHADER,
          "#version 150 compatibility\nout gl_PerVertex { vec4 gl_Position; vec4 gl_ClipVertex; "
          "vec4 gl_TexCoord[2]; vec4 gl_FrontColor; };\n"
          "void main() { gl_Position = gl_Vertex; gl_ClipVertex = gl_Vertex;\n"
          "  gl_TexCoord[1] = vec4(0.5); gl_FrontColor = vec4(1.0, 0.5, 0.25, 1.0); }\n"},
         {0x8DD9 /* GL_GEOMETRY_SHADER */,
          "#version 150 compatibility\nlayout(triangles) in;\n"
          "layout(triangle_strip, max_vertices = 3) out;\n"
          "in gl_PerVertex { vec4 gl_Position; vec4 gl_ClipVertex; vec4 gl_TexCoord[2]; vec4 "
          "gl_FrontColor; } gl_in[];\nvarying float unused;\nvoid main() {\n"
          "  for (int i = 0; i < 3; i++) {\n"
          "    gl_Position = gl_in[i].gl_Position;\n"
          "    gl_ClipVertex = gl_in[i].gl_ClipVertex;\n"
          "    gl_FrontColor = gl_in[i].gl_FrontColor * gl_in[i].gl_TexCoord[1].x;\n"
          "    unused = 0.0;\n"
          "    EmitVertex();\n  }\n}\n"},
         {GL_FRAGMENT_SHADER, kColourFs}},
        {});
    c.s.call("glClipPlane", {Calls::u(0x3000), Calls::floats({1, 0, 0, -0.25f})});
    c.call("glEnable", {Calls::u(0x3000 /* GL_CLIP_PLANE0 */)});
    c.pointer("glVertexPointer", kVertexArray, 2, {-1, -1, 1, -1, -1, 1, 1, 1});
    c.s.draw_arrays(GL_TRIANGLE_STRIP, 0, 4);
    EXPECT_TRUE(c.s.stats().gl_errors.empty());
    expect_near(c.s.pixel(6, 4), 0.5f, 0.25f, 0.125f, 0.5f);
    expect_near(c.s.pixel(4, 4), 0, 0, 0, 0);
}

// GL 2.1 §6.1.14: glPushAttrib saves the groups its mask names and
// glPopAttrib restores them, leaving the others as they are; popping an
// empty stack is GL_STACK_UNDERFLOW. glPushClientAttrib's
// GL_CLIENT_VERTEX_ARRAY_BIT saves the vertex arrays.
TEST(Compat, PushAttribSavesTheGroupsItNamesAndPopAttribRestoresThem) {
    Compat c;
    c.s.program(
        "#version 110\nvoid main() { gl_Position = gl_Vertex; gl_FrontColor = gl_Color; }\n",
        kColourFs, {});
    c.pointer("glVertexPointer", kVertexArray, 2, {-1, -1, 1, -1, -1, 1, 1, 1});
    c.f("glColor4f", {1, 0, 0, 1});
    c.s.call("glPushAttrib",
             {Calls::u(0x00000001 /* GL_CURRENT_BIT */ | 0x00004000 /* GL_COLOR_BUFFER_BIT */)});
    c.f("glColor4f", {0, 1, 0, 1});
    c.s.call("glColorMask", {Calls::u(0), Calls::u(1), Calls::u(1), Calls::u(1)});
    c.s.call("glPushAttrib", {Calls::u(0x00002000 /* GL_ENABLE_BIT */)});
    c.call("glEnable", {Calls::u(0x0BC0 /* GL_ALPHA_TEST */)});
    c.s.call("glAlphaFunc", {Calls::u(0x0200 /* GL_NEVER */), Calls::f(0)});
    c.s.call("glPopAttrib", {});  // the alpha test off again; its function stays GL_NEVER
    c.s.call("glPushClientAttrib", {Calls::u(0x2 /* GL_CLIENT_VERTEX_ARRAY_BIT */)});
    c.s.call("glDisableClientState", {Calls::u(kVertexArray)});
    c.s.call("glPopClientAttrib", {});
    // Inside the first push: green, written through the mask without red.
    c.s.draw_arrays(GL_TRIANGLE_STRIP, 0, 4);
    expect_near(c.s.pixel(4, 4), 0, 1, 0, 1);
    c.s.call("glPopAttrib", {});
    // Red again, and every channel written.
    c.s.draw_arrays(GL_TRIANGLE_STRIP, 0, 4);
    expect_near(c.s.pixel(4, 4), 1, 0, 0, 1);
    EXPECT_TRUE(c.s.stats().gl_errors.empty());
    // GL_COLOR_BUFFER_BIT restores the alpha test's function too.
    c.s.call("glPushAttrib", {Calls::u(0x00004000)});
    c.s.call("glAlphaFunc", {Calls::u(0x0200), Calls::f(0)});
    c.s.call("glPopAttrib", {});
    c.call("glEnable", {Calls::u(0x0BC0)});
    c.f("glColor4f", {0, 0, 1, 1});
    c.s.draw_arrays(GL_TRIANGLE_STRIP, 0, 4);
    expect_near(c.s.pixel(4, 4), 0, 0, 1, 1);  // GL_ALWAYS, not GL_NEVER
    c.s.call("glPopAttrib", {});
    EXPECT_EQ(c.s.stats().gl_errors.size(), 1u);
}

// GL 2.1 §3.8.10: "If ... the texture is not complete, ... texture
// application is disabled for that unit": the fixed-function fragment
// colour passes through (a shader's lookup would read (0, 0, 0, 1)). One
// level and the initial GL_NEAREST_MIPMAP_LINEAR make a 2x2 texture
// incomplete.
TEST(Compat, AnIncompleteTextureDisablesFixedFunctionTexturing) {
    auto draw = [](bool complete) {
        Compat c;
        c.s.call("glGenTextures", {Calls::i(1), Calls::arr(Calls::u(5))});
        c.s.call("glBindTexture", {Calls::u(GL_TEXTURE_2D), Calls::u(5)});
        if (complete)
            c.s.call("glTexParameteri", {Calls::u(GL_TEXTURE_2D), Calls::u(GL_TEXTURE_MIN_FILTER),
                                         Calls::i(GL_NEAREST)});
        const std::vector<uint8_t> red(2 * 2 * 4, 255);
        c.s.call("glTexImage2D",
                 {Calls::u(GL_TEXTURE_2D), Calls::i(0), Calls::u(GL_RGBA), Calls::i(2), Calls::i(2),
                  Calls::i(0), Calls::u(GL_RGBA), Calls::u(GL_UNSIGNED_BYTE), Calls::blob(red)});
        c.call("glEnable", {Calls::u(GL_TEXTURE_2D)});
        c.s.call("glTexEnvi",
                 {Calls::u(0x2300), Calls::u(0x2200), Calls::i(0x1E01 /* GL_REPLACE */)});
        c.quad({{{0, 1, 0}, {0, 1, 0}, {0, 1, 0}, {0, 1, 0}}});
        EXPECT_TRUE(c.s.stats().gl_errors.empty());
        return c.s.pixel(4, 4);
    };
    expect_near(draw(true), 1, 1, 1, 1);
    expect_near(draw(false), 0, 1, 0, 1);
}

// Mesa's compatibility contexts take glEnable(GL_VERTEX_ARRAY) (and the
// other client arrays) as glEnableClientState (main/enable.c), which piglit
// and older programs rely on; glDisable turns the array off again.
TEST(Compat, EnablingAClientArrayIsEnablingItsClientState) {
    Compat c;
    c.s.program(
        "#version 110\nvoid main() { gl_Position = gl_Vertex; gl_FrontColor = vec4(1.0); }\n",
        kColourFs, {});
    c.s.call("glVertexPointer", {Calls::i(2), Calls::u(GL_FLOAT), Calls::i(0),
                                 Calls::blob(bytes_of({-1, -1, 1, -1, -1, 1, 1, 1}))});
    c.call("glEnable", {Calls::u(kVertexArray)});
    c.s.draw_arrays(GL_TRIANGLE_STRIP, 0, 4);
    EXPECT_TRUE(c.s.stats().gl_errors.empty());
    expect_near(c.s.pixel(4, 4), 1, 1, 1, 1);
}

// GL 2.1 §3.4.1: without point sprites a point's width is rounded to an
// integer w; for even w the w x w fragments are centred on (floor(x_w +
// 1/2), floor(y_w + 1/2)), for odd w on (floor(x_w) + 1/2, floor(y_w) +
// 1/2). A point at the centre of pixel (4, 4) of size 4 covers pixels 3 to
// 6; of size 2.6 (w = 3), pixels 3 to 5.
TEST(Compat, LegacyPointsRoundTheirSizeAndSitOnWholePixels) {
    for (const auto& [size, lo, hi] : {std::tuple{4.0f, 3u, 6u}, std::tuple{2.6f, 3u, 5u}}) {
        Compat c;
        c.s.program(
            "#version 110\nvoid main() { gl_Position = gl_Vertex; gl_FrontColor = vec4(1.0); }\n",
            kColourFs, {});
        c.s.call("glPointSize", {Calls::f(size)});
        c.pointer("glVertexPointer", kVertexArray, 2, {0.125f, 0.125f});
        c.s.draw_arrays(GL_POINTS, 0, 1);
        for (uint32_t y = 0; y < 8; ++y)
            for (uint32_t x = 0; x < 8; ++x) {
                const bool in = x >= lo && x <= hi && y >= lo && y <= hi;
                EXPECT_EQ(c.s.pixel(x, y)[0], in ? 1.0f : 0.0f) << size << ": " << x << "," << y;
            }
    }
}

// GL 2.1 §2.6.2: "Each vertex ... has an associated flag, called the edge
// flag ... [it] indicates whether or not the vertex is the starting point
// of a boundary edge"; §3.5.4: in polygon mode LINE "edges flagged as
// boundary edges are drawn", in POINT mode the vertices that start one. A
// quad's decomposition adds an inner edge that is never a boundary: its
// diagonal is not drawn, and its shared vertices are drawn once.
TEST(Compat, PolygonModesDrawOnlyTheBoundaryEdgesTheEdgeFlagsMark) {
    Compat c;
    constexpr uint32_t kLineMode = 0x1B01, kPointMode = 0x1B00;
    // Window (1.5, 1.5) to (6.5, 6.5): the pixel centres of 1 .. 6.
    const float lo = -0.625f, hi = 0.625f;
    const float corners[4][2] = {{lo, lo}, {hi, lo}, {hi, hi}, {lo, hi}};
    auto quad = [&](bool first_edge) {
        c.call("glBegin", {Calls::u(kQuads)});
        for (int v = 0; v < 4; ++v) {
            c.call("glEdgeFlag", {Calls::u(v == 0 ? first_edge : 1)});
            c.f("glVertex2f", {corners[v][0], corners[v][1]});
        }
        c.call("glEnd", {});
        c.call("glEdgeFlag", {Calls::u(1)});
    };
    c.call("glPolygonMode", {Calls::u(GL_FRONT_AND_BACK), Calls::u(kLineMode)});
    c.f("glColor4f", {1, 1, 1, 1});
    quad(true);
    expect_near(c.s.pixel(3, 1), 1, 1, 1, 1);  // bottom edge
    expect_near(c.s.pixel(1, 3), 1, 1, 1, 1);  // left edge
    expect_near(c.s.pixel(6, 3), 1, 1, 1, 1);  // right edge
    expect_near(c.s.pixel(4, 3), 0, 0, 0, 0);  // on the diagonal (6.5, 1.5) - (1.5, 6.5)
    c.call("glClear", {Calls::u(GL_COLOR_BUFFER_BIT)});
    quad(false);  // the edge from vertex 0 is not a boundary
    expect_near(c.s.pixel(3, 1), 0, 0, 0, 0);
    expect_near(c.s.pixel(1, 3), 1, 1, 1, 1);
    // Points: each vertex that starts a boundary edge, once (added up here).
    c.call("glClear", {Calls::u(GL_COLOR_BUFFER_BIT)});
    c.call("glPolygonMode", {Calls::u(GL_FRONT_AND_BACK), Calls::u(kPointMode)});
    c.call("glEnable", {Calls::u(GL_BLEND)});
    c.call("glBlendFunc", {Calls::u(GL_ONE), Calls::u(GL_ONE)});
    c.f("glColor4f", {0.25f, 0.25f, 0.25f, 0.25f});
    quad(false);
    expect_near(c.s.pixel(1, 1), 0, 0, 0, 0);  // vertex 0 starts no boundary edge
    for (auto [x, y] : {std::pair{6u, 1u}, {6u, 6u}, {1u, 6u}})
        expect_near(c.s.pixel(x, y), 0.25f, 0.25f, 0.25f, 0.25f);
}
