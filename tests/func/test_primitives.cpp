// Primitive assembly for geometry shaders and for the adjacency modes:
// which vertices each primitive gets, in the order GL 4.6 §10.1 and its
// Table 10.1 give them; and the primitive numbers a fragment shader sees.

#include <gtest/gtest.h>

#include <GLES3/gl32.h>

#include <numeric>
#include <vector>

#include "func/pipeline.hpp"
#include "support/gl_scene.hpp"

using namespace gpusim;
using namespace gpusim::func;

namespace {

std::vector<uint32_t> refs(uint32_t n) {
    std::vector<uint32_t> r(n);
    std::iota(r.begin(), r.end(), 0u);
    return r;
}

std::vector<std::vector<uint32_t>> geometry_input(uint32_t mode, uint32_t n, uint32_t nv) {
    std::vector<GeomPrim> out;
    uint32_t id = 0;
    const auto r = refs(n);
    assemble_geometry_input(mode, r.data(), n, id, 0, out);
    std::vector<std::vector<uint32_t>> v;
    for (const auto& p : out) v.emplace_back(p.v, p.v + nv);
    return v;
}

std::vector<std::vector<uint32_t>> drawn(uint32_t mode, uint32_t n) {
    std::vector<Primitive> out;
    const auto r = refs(n);
    assemble(mode, r.data(), n, out);
    std::vector<std::vector<uint32_t>> v;
    for (const auto& p : out) v.emplace_back(p.v, p.v + p.count);
    return v;
}

using V = std::vector<std::vector<uint32_t>>;

}  // namespace

// GL 4.6 §10.1.13: "vertices 4i+1 through 4i+4 ... the segment is drawn
// between vertices 4i+2 and 4i+3" (1-based); §10.1.12 for strips: segment
// i between i+2 and i+3, with i+1 and i+4 adjacent.
TEST(Primitives, LinesWithAdjacency) {
    EXPECT_EQ(geometry_input(GL_LINES_ADJACENCY, 9, 4), (V{{0, 1, 2, 3}, {4, 5, 6, 7}}));
    EXPECT_EQ(drawn(GL_LINES_ADJACENCY, 9), (V{{1, 2}, {5, 6}}));
    EXPECT_EQ(geometry_input(GL_LINE_STRIP_ADJACENCY, 6, 4),
              (V{{0, 1, 2, 3}, {1, 2, 3, 4}, {2, 3, 4, 5}}));
    EXPECT_EQ(drawn(GL_LINE_STRIP_ADJACENCY, 6), (V{{1, 2}, {2, 3}, {3, 4}}));
}

// §10.1.14: "vertices 6i+1, 6i+3, and 6i+5 ... determine a triangle;
// vertices 6i+2, 6i+4 and 6i+6 are the adjacent ones". A geometry shader
// sees all six in order.
TEST(Primitives, TrianglesWithAdjacency) {
    EXPECT_EQ(geometry_input(GL_TRIANGLES_ADJACENCY, 13, 6),
              (V{{0, 1, 2, 3, 4, 5}, {6, 7, 8, 9, 10, 11}}));
    EXPECT_EQ(drawn(GL_TRIANGLES_ADJACENCY, 13), (V{{0, 2, 4}, {6, 8, 10}}));
}

// Table 10.1 (1-based): with one triangle, vertices 1 3 5 and adjacent 2 6
// 4; the first 1 3 5 with 2 7 4; middle ones 2i+1 2i+3 2i+5 (even i) or
// 2i+3 2i+1 2i+5 (odd i) with 2i-1 then 2i+7 and 2i+4 (even) or 2i+4 and
// 2i+7 (odd); the last takes 2i+6 for 2i+7. The shader's order is vertex,
// adjacent, vertex, adjacent, vertex, adjacent. (piglit's
// triangle-strip-adj, which passes on llvmpipe, passes here too.)
TEST(Primitives, TriangleStripsWithAdjacencyFollowTable10_1) {
    EXPECT_EQ(geometry_input(GL_TRIANGLE_STRIP_ADJACENCY, 6, 6), (V{{0, 1, 2, 5, 4, 3}}));
    // Four triangles from 12 vertices: first, middle (odd), middle (even), last (odd).
    EXPECT_EQ(
        geometry_input(GL_TRIANGLE_STRIP_ADJACENCY, 12, 6),
        (V{{0, 1, 2, 6, 4, 3}, {4, 0, 2, 5, 6, 8}, {4, 2, 6, 10, 8, 7}, {8, 4, 6, 9, 10, 11}}));
    EXPECT_EQ(drawn(GL_TRIANGLE_STRIP_ADJACENCY, 12),
              (V{{0, 2, 4}, {4, 2, 6}, {4, 6, 8}, {8, 6, 10}}));
}

// The other modes reach a geometry shader as they are drawn, and
// gl_PrimitiveIDIn counts on across calls for one instance.
TEST(Primitives, GeometryInputOfOrdinaryModesNumbersThePrimitives) {
    EXPECT_EQ(geometry_input(GL_TRIANGLE_STRIP, 5, 3), (V{{0, 1, 2}, {2, 1, 3}, {2, 3, 4}}));
    EXPECT_EQ(geometry_input(GL_LINE_LOOP, 3, 2), (V{{0, 1}, {1, 2}, {2, 0}}));
    std::vector<GeomPrim> out;
    uint32_t id = 0;
    const auto r = refs(6);
    assemble_geometry_input(GL_POINTS, r.data(), 3, id, 1, out);
    assemble_geometry_input(GL_POINTS, r.data() + 3, 3, id, 1, out);
    ASSERT_EQ(out.size(), 6u);
    for (uint32_t k = 0; k < 6; ++k) {
        EXPECT_EQ(out[k].primitive_id, k);
        EXPECT_EQ(out[k].instance, 1u);
    }
}

// gl_PrimitiveID in a fragment shader with no geometry shader (GLSL 4.60
// §7.1.5, GL 4.6 §15.2.2): "the value that would have been given to
// gl_PrimitiveIDIn ... had a geometry shader been present": the primitive's
// number in its instance, from 0 (restarts do not reset it).
TEST(PrimitiveId, WithoutAGeometryShaderItCountsTheInstancesPrimitives) {
    test::GlScene s(8, 8);
    s.float_target();
    s.program("#version 320 es\nin vec2 pos;\nvoid main() { gl_Position = vec4(pos, 0.0, 1.0); }\n",
              "#version 320 es\nprecision highp float;\nout vec4 o;\n"
              "void main() { o = vec4(float(gl_PrimitiveID) / 4.0, 0.0, 0.0, 1.0); }\n",
              {{"pos", 0}});
    // Four triangles, one per quarter of the window (bottom-left, bottom-right,
    // top-left, top-right), in that order.
    s.attrib(0, 2,
             {-1, -1, 0, -1, -1, 0, 0, -1, 1, -1, 0, 0, -1, 0, 0, 0, -1, 1, 0, 0, 1, 0, 0, 1});
    s.draw_arrays(GL_TRIANGLES, 0, 12);
    EXPECT_FLOAT_EQ(s.pixel(0, 0)[0], 0.0f);
    EXPECT_FLOAT_EQ(s.pixel(4, 0)[0], 0.25f);
    EXPECT_FLOAT_EQ(s.pixel(0, 4)[0], 0.5f);
    EXPECT_FLOAT_EQ(s.pixel(4, 4)[0], 0.75f);
    EXPECT_TRUE(s.stats().gl_errors.empty());
}

// glPolygonMode (GL 4.6 §14.6.4): "GL_LINE: polygon edges are drawn as line
// segments", after culling; GL_POINT draws the vertices. A triangle across
// the window in GL_LINE mode colours its edges and leaves its inside alone.
TEST(PolygonMode, LineDrawsATrianglesEdgesOnly) {
    test::GlScene s(16, 16);
    s.float_target();
    s.program("#version 320 es\nin vec2 pos;\nvoid main() { gl_Position = vec4(pos, 0.0, 1.0); }\n",
              "#version 320 es\nprecision highp float;\nout vec4 o;\n"
              "void main() { o = vec4(1.0, 0.0, 0.0, 1.0); }\n",
              {{"pos", 0}});
    // Corners at pixel centres (0.5, 0.5), (14.5, 0.5) and (0.5, 14.5).
    const float a = -1.0f + 1.0f / 16, b = -1.0f + 29.0f / 16;
    s.attrib(0, 2, {a, a, b, a, a, b});
    s.call("glPolygonMode",
           {test::Calls::u(0x0408 /* GL_FRONT_AND_BACK */), test::Calls::u(0x1B01)});
    s.draw_arrays(GL_TRIANGLES, 0, 3);
    EXPECT_FLOAT_EQ(s.pixel(7, 0)[0], 1.0f);  // the bottom edge
    EXPECT_FLOAT_EQ(s.pixel(0, 7)[0], 1.0f);  // the left edge
    EXPECT_FLOAT_EQ(s.pixel(4, 4)[0], 0.0f);  // inside: not filled
    EXPECT_FLOAT_EQ(s.pixel(7, 7)[0], 1.0f);  // the diagonal
    EXPECT_TRUE(s.stats().gl_errors.empty());
    // GL_FRONT alone is an error in the core profile, and changes nothing.
    s.call("glPolygonMode", {test::Calls::u(0x0404 /* GL_FRONT */), test::Calls::u(0x1B02)});
    EXPECT_FALSE(s.stats().gl_errors.empty());
}

// Piglit's primitive-id-no-gs-point: in polygon mode GL_POINT each of a
// triangle's vertices is a point, but a polygon is processed (lit, clipped,
// culled) before the mode applies (GL 4.6 §14.6.4), so its flat inputs are
// the triangle's provoking vertex's (the last, §13.6) at every point, as
// they are in GL_FILL.
TEST(PolygonMode, PointsOfATriangleTakeItsProvokingVertexsFlatInputs) {
    test::GlScene s(16, 16);
    s.float_target();
    s.program(
        "#version 320 es\nin vec2 pos;\nflat out int vid;\n"
        "void main() { vid = gl_VertexID; gl_Position = vec4(pos, 0.0, 1.0); }\n",
        "#version 320 es\nprecision highp float;\nflat in int vid;\nout vec4 o;\n"
        "void main() { o = vec4(float(vid + 1) / 4.0, 0.0, 0.0, 1.0); }\n",
        {{"pos", 0}});
    const float a = -1.0f + 1.0f / 16, b = -1.0f + 29.0f / 16;
    s.attrib(0, 2, {a, a, b, a, a, b});
    s.call("glPolygonMode",
           {test::Calls::u(0x0408 /* GL_FRONT_AND_BACK */), test::Calls::u(0x1B00 /* GL_POINT */)});
    s.draw_arrays(GL_TRIANGLES, 0, 3);
    for (const auto& [x, y] : {std::pair{0u, 0u}, {14u, 0u}, {0u, 14u}})
        EXPECT_FLOAT_EQ(s.pixel(x, y)[0], 0.75f) << x << "," << y;
    EXPECT_FLOAT_EQ(s.pixel(7, 7)[0], 0.0f) << "not filled";
    EXPECT_TRUE(s.stats().gl_errors.empty());
}

// ES 3.2 §11.3.4.6 / GLSL ES 3.20 §7.1.3: a geometry shader's gl_Layer is
// the fragment shader's, "the same value written by the geometry shader"
// (flat over the primitive, the provoking vertex's), and 0 where no stage
// writes it (ARB_fragment_layer_viewport); a framebuffer that is not layered
// is drawn whatever the value.
TEST(Layer, AGeometryShadersLayerReachesTheFragmentShader) {
    test::GlScene s(8, 8);
    s.float_target();
    const std::string vs =
        "#version 320 es\nin vec2 pos;\nvoid main() { gl_Position = vec4(pos, 0.0, 1.0); }\n";
    const std::string fs =
        "#version 320 es\nprecision highp float;\nout vec4 o;\n"
        "void main() { o = vec4(float(gl_Layer), 0.0, 0.0, 1.0); }\n";
    s.program({{GL_VERTEX_SHADER, vs},
               {GL_GEOMETRY_SHADER,
                "#version 320 es\nlayout(triangles) in;\n"
                "layout(triangle_strip, max_vertices = 3) out;\n"
                "void main() { for (int i = 0; i < 3; ++i) {\n"
                "  gl_Position = gl_in[i].gl_Position; gl_Layer = 7 + gl_PrimitiveIDIn;\n"
                "  EmitVertex(); } }\n"},
               {GL_FRAGMENT_SHADER, fs}},
              {{"pos", 0}});
    // Two triangles: the left half (primitive 0) and the right (primitive 1).
    s.attrib(0, 2, {-1, -1, 0, -1, -1, 1, 0, -1, 1, -1, 0, 1});
    s.draw_arrays(GL_TRIANGLES, 0, 6);
    EXPECT_FLOAT_EQ(s.pixel(0, 0)[0], 7.0f);
    EXPECT_FLOAT_EQ(s.pixel(5, 0)[0], 8.0f);
    // Without a geometry shader nothing writes it: 0.
    s.program(vs, fs, {{"pos", 0}});
    s.draw_arrays(GL_TRIANGLES, 0, 6);
    EXPECT_FLOAT_EQ(s.pixel(0, 0)[0], 0.0f);
    EXPECT_TRUE(s.stats().gl_errors.empty());
}

// GLSL ES 3.20 §7.1.3 (OES_sample_variables): gl_SampleMaskIn has "a bit
// set for each sample covered by the primitive". A 4x pixel that a
// rectangle's edge at x = 2.5 pixels crosses has its samples 0 and 2 covered
// (at x offsets 6/16 and 2/16 of the standard pattern), 1 and 3 not.
TEST(SampleMaskIn, HasABitForEachCoveredSample) {
    test::GlScene s(8, 8, 4);
    s.program("#version 320 es\nin vec2 pos;\nvoid main() { gl_Position = vec4(pos, 0.0, 1.0); }\n",
              "#version 320 es\nprecision highp float;\nout vec4 o;\n"
              "void main() { o = vec4(float(bitCount(gl_SampleMaskIn[0])) / 4.0,\n"
              "                       float(gl_SampleMaskIn[0]) / 15.0, 0.0, 1.0); }\n",
              {{"pos", 0}});
    const float e = 2.5f / 8.0f * 2.0f - 1.0f;
    s.attrib(0, 2, {-1, -1, e, -1, -1, 1, e, -1, e, 1, -1, 1});
    s.draw_arrays(GL_TRIANGLES, 0, 6);
    // Pixel 0: every sample covered, each with the whole mask.
    for (uint32_t k = 0; k < 4; ++k) {
        EXPECT_NEAR(s.pixel(k % 2, k / 2)[0], 1.0f, 1e-6f) << k;
        EXPECT_NEAR(s.pixel(k % 2, k / 2)[1], 1.0f, 1e-6f) << k;
    }
    // Pixel (2, 0): samples 0 and 2 (slots (4, 0) and (4, 1)) hold mask 5.
    EXPECT_NEAR(s.pixel(4, 0)[0], 0.5f, 1.0f / 255);
    EXPECT_NEAR(s.pixel(4, 0)[1], 5.0f / 15.0f, 1.0f / 255);
    EXPECT_NEAR(s.pixel(4, 1)[1], 5.0f / 15.0f, 1.0f / 255);
    EXPECT_EQ(s.pixel(5, 0)[1], 0.0f);  // sample 1: not covered, not drawn
    EXPECT_EQ(s.pixel(5, 1)[1], 0.0f);  // sample 3
    EXPECT_TRUE(s.stats().gl_errors.empty());
}

// GL 4.6 §10.2.1: a desktop vertex array of GL_DOUBLE is read as float
// (glVertexAttribPointer, and the compatibility glVertexPointer). A
// triangle over the left half, its corners as doubles, covers exactly that
// half.
TEST(VertexFetch, DoubleArraysAreReadAsFloats) {
    test::GlScene s(8, 8, 0, true);
    s.float_target();
    s.program("#version 130\nin vec2 pos;\nvoid main() { gl_Position = vec4(pos, 0.0, 1.0); }\n",
              "#version 130\nout vec4 o;\nvoid main() { o = vec4(1.0, 0.0, 0.0, 1.0); }\n",
              {{"pos", 0}});
    const std::vector<double> v = {-1, -1, 0, -1, -1, 1, 0, -1, 0, 1, -1, 1};
    std::vector<uint8_t> bytes(v.size() * 8);
    std::memcpy(bytes.data(), v.data(), bytes.size());
    s.call("glEnableVertexAttribArray", {test::Calls::u(0)});
    s.call("glVertexAttribPointer",
           {test::Calls::u(0), test::Calls::i(2), test::Calls::u(0x140A /* GL_DOUBLE */),
            test::Calls::u(0), test::Calls::i(0), test::Calls::blob(bytes)});
    s.draw_arrays(GL_TRIANGLES, 0, 6);
    EXPECT_FLOAT_EQ(s.pixel(0, 0)[0], 1.0f);
    EXPECT_FLOAT_EQ(s.pixel(3, 7)[0], 1.0f);
    EXPECT_FLOAT_EQ(s.pixel(4, 0)[0], 0.0f);
    EXPECT_TRUE(s.stats().gl_errors.empty());
}
