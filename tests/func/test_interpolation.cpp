// Attribute interpolation through the whole pipeline: a textured ground
// plane receding from the camera, rendered with the driver and the
// functional GPU into a float target, against the perspective-correct
// values found by intersecting each pixel's view ray with the plane (GLM),
// and far from the affine (screen-linear) values.

#include <gtest/gtest.h>

#include <glm/glm.hpp>
#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/type_ptr.hpp>

#include "support/gl_scene.hpp"

using namespace gpusim;

TEST(Interpolation, PerspectiveCorrectOnARecedingPlane) {
    test::GlScene s(64, 64);
    s.float_target();
    const uint32_t p = s.program(
        "attribute vec3 pos;\nattribute vec2 uv;\nuniform mat4 mvp;\nvarying highp vec2 t;\n"
        "void main() { t = uv; gl_Position = mvp * vec4(pos, 1.0); }\n",
        "precision highp float;\nvarying highp vec2 t;\nvoid main() { gl_FragColor = vec4(t, 0.0, "
        "1.0); }\n",
        {{"pos", 0}, {"uv", 1}});
    const glm::mat4 proj = glm::perspective(glm::radians(60.0f), 1.0f, 0.5f, 50.0f);
    s.uniform_matrix(p, "mvp", glm::value_ptr(proj));
    // The plane y = -1 from z = -1 to z = -20, x in [-2, 2]; uv = ((x + 2) / 4, (-1 - z) / 19).
    const std::vector<float> pos = {-2, -1, -1, 2, -1, -1,  2,  -1, -20,
                                    -2, -1, -1, 2, -1, -20, -2, -1, -20};
    std::vector<float> uv;
    for (size_t i = 0; i < pos.size(); i += 3) {
        uv.push_back((pos[i] + 2) / 4);
        uv.push_back((-1 - pos[i + 2]) / 19);
    }
    s.attrib(0, 3, pos);
    s.attrib(1, 2, uv);
    s.draw_arrays(GL_TRIANGLES, 0, 6);

    const glm::mat4 inv = glm::inverse(proj);
    int checked = 0;
    float worst_affine = 0;
    for (uint32_t y = 0; y < 64; ++y)
        for (uint32_t x = 0; x < 64; ++x) {
            // The view ray through the pixel centre.
            const float nx = (float(x) + 0.5f) / 32 - 1, ny = (float(y) + 0.5f) / 32 - 1;
            glm::vec4 a = inv * glm::vec4(nx, ny, -1, 1), b = inv * glm::vec4(nx, ny, 1, 1);
            const glm::vec3 o = glm::vec3(a) / a.w, d = glm::normalize(glm::vec3(b) / b.w - o);
            if (d.y >= -1e-4f) continue;
            const float tr = (-1 - o.y) / d.y;
            const glm::vec3 hit = o + tr * d;
            if (hit.x < -1.95f || hit.x > 1.95f || hit.z > -1.05f || hit.z < -19.9f)
                continue;  // away from the edges
            const float u = (hit.x + 2) / 4, v = (-1 - hit.z) / 19;
            const auto got = s.pixel(x, y);
            // Vertices snap to 1/256 pixel, which shifts v by up to its
            // screen slope (about 0.05 per pixel near the horizon) / 512.
            EXPECT_NEAR(got[0], u, 5e-4f) << x << "," << y;
            EXPECT_NEAR(got[1], v, 5e-4f) << x << "," << y;
            ++checked;
            // Screen-linear interpolation of v between the near edge and the
            // far edge, for contrast: far from the correct value.
            const float y_near =
                ((proj * glm::vec4(0, -1, -1, 1)).y / (proj * glm::vec4(0, -1, -1, 1)).w + 1) * 32;
            const float y_far =
                ((proj * glm::vec4(0, -1, -20, 1)).y / (proj * glm::vec4(0, -1, -20, 1)).w + 1) *
                32;
            const float affine = (float(y) + 0.5f - y_near) / (y_far - y_near);
            worst_affine = std::max(worst_affine, std::fabs(affine - v));
        }
    EXPECT_GT(checked, 500);
    EXPECT_GT(worst_affine, 0.2f);
}

// GLSL 4.60 / ES 3.20 §8.13.2 (interpolation functions): interpolateAtOffset
// "will return the value of the input interpolant variable evaluated at an
// offset from the center of the pixel specified by offset"; at a zero offset,
// at the centroid of a single-sampled pixel and at a sample "if multisample
// buffers are not available" the value is the one the input has at the
// centre, bit for bit. On the receding plane, perspective-correct at the
// offset: the value the view ray half a pixel to the right meets.
TEST(Interpolation, InterpolateAtOffsetCentroidAndSample) {
    test::GlScene s(64, 64);
    s.float_target();
    const uint32_t p = s.program(
        "#version 320 es\nin vec3 pos;\nin vec2 uv;\nuniform mat4 mvp;\nout highp vec2 t;\n"
        "void main() { t = uv; gl_Position = mvp * vec4(pos, 1.0); }\n",
        "#version 320 es\nprecision highp float;\nin highp vec2 t;\nuniform vec2 zero;\n"
        "out vec4 o;\nvoid main() {\n"
        "  vec2 right = interpolateAtOffset(t, vec2(0.5, 0.0));\n"
        "  bool same = interpolateAtOffset(t, zero) == t && interpolateAtCentroid(t) == t &&\n"
        "              interpolateAtSample(t, 0) == t;\n"
        "  o = vec4(right, same ? 1.0 : 0.0, 1.0);\n}\n",
        {{"pos", 0}, {"uv", 1}});
    const glm::mat4 proj = glm::perspective(glm::radians(60.0f), 1.0f, 0.5f, 50.0f);
    s.uniform_matrix(p, "mvp", glm::value_ptr(proj));
    const std::vector<float> pos = {-2, -1, -1, 2, -1, -1,  2,  -1, -20,
                                    -2, -1, -1, 2, -1, -20, -2, -1, -20};
    std::vector<float> uv;
    for (size_t i = 0; i < pos.size(); i += 3) {
        uv.push_back((pos[i] + 2) / 4);
        uv.push_back((-1 - pos[i + 2]) / 19);
    }
    s.attrib(0, 3, pos);
    s.attrib(1, 2, uv);
    s.draw_arrays(GL_TRIANGLES, 0, 6);
    const glm::mat4 inv = glm::inverse(proj);
    int checked = 0;
    for (uint32_t y = 0; y < 64; ++y)
        for (uint32_t x = 0; x < 64; ++x) {
            // The view ray through the pixel centre moved half a pixel right.
            const float nx = (float(x) + 1.0f) / 32 - 1, ny = (float(y) + 0.5f) / 32 - 1;
            glm::vec4 a = inv * glm::vec4(nx, ny, -1, 1), b = inv * glm::vec4(nx, ny, 1, 1);
            const glm::vec3 o = glm::vec3(a) / a.w, d = glm::normalize(glm::vec3(b) / b.w - o);
            if (d.y >= -1e-4f) continue;
            const glm::vec3 hit = o + (-1 - o.y) / d.y * d;
            if (hit.x < -1.9f || hit.x > 1.9f || hit.z > -1.1f || hit.z < -19.8f) continue;
            const auto got = s.pixel(x, y);
            EXPECT_NEAR(got[0], (hit.x + 2) / 4, 5e-4f) << x << "," << y;
            EXPECT_NEAR(got[1], (-1 - hit.z) / 19, 5e-4f) << x << "," << y;
            EXPECT_EQ(got[2], 1.0f) << "the centre's value differs at " << x << "," << y;
            ++checked;
        }
    EXPECT_GT(checked, 500);
}

// A value all three vertices share, interpolated as llvmpipe's plane
// equations do: when the vertices' w are equal (flat geometry, piglit's
// rectangles, any 2D draw) it comes out bit for bit, as shaders comparing a
// varying with == expect, since the plane of the value divided by the plane
// of 1/w is then the value over 1; with differing w the plane of c/w over
// the plane of 1/w rounds, here by less than a millionth of the value.
TEST(Interpolation, AValueTheVerticesShareComesOutExactlyWhenTheirWAreEqual) {
    for (bool perspective : {false, true}) {
        test::GlScene s(64, 64);
        s.float_target();
        const uint32_t p = s.program(
            "attribute vec3 pos;\nattribute float c;\nuniform mat4 mvp;\nvarying highp float v;\n"
            "varying highp float w;\n"
            "void main() { v = c; w = c * 3.0; gl_Position = mvp * vec4(pos, 1.0); }\n",
            "precision highp float;\nvarying highp float v;\nvarying highp float w;\n"
            "void main() { gl_FragColor = vec4(v, w, 0.0, 1.0); }\n",
            {{"pos", 0}, {"c", 1}});
        const glm::mat4 proj = perspective
                                   ? glm::perspective(glm::radians(60.0f), 1.0f, 0.5f, 50.0f)
                                   : glm::scale(glm::mat4(1.0f), glm::vec3(0.4f, 0.4f, 0.04f));
        s.uniform_matrix(p, "mvp", glm::value_ptr(proj));
        // A floor receding from the viewer: y = -1, z from -1 to -20 (seen
        // from above without the perspective, as a rectangle).
        const std::vector<float> pos = perspective
                                           ? std::vector<float>{-2, -1, -1, 2, -1, -1,  2,  -1, -20,
                                                                -2, -1, -1, 2, -1, -20, -2, -1, -20}
                                           : std::vector<float>{-2, -2, -1, 2, -2, -1, 2,  2, -1,
                                                                -2, -2, -1, 2, 2,  -1, -2, 2, -1};
        s.attrib(0, 3, pos);
        s.attrib(1, 1, std::vector<float>(6, 0.1f));
        s.draw_arrays(GL_TRIANGLES, 0, 6);
        int covered = 0;
        for (uint32_t y = 0; y < 64; ++y)
            for (uint32_t x = 0; x < 64; ++x) {
                const auto got = s.pixel(x, y);
                if (got[3] != 1.0f) continue;
                if (perspective) {
                    EXPECT_NEAR(got[0], 0.1f, 1e-7f) << x << "," << y;
                    EXPECT_NEAR(got[1], 0.1f * 3.0f, 3e-7f) << x << "," << y;
                } else {
                    EXPECT_EQ(got[0], 0.1f) << x << "," << y;
                    EXPECT_EQ(got[1], 0.1f * 3.0f) << x << "," << y;
                }
                ++covered;
            }
        EXPECT_GT(covered, 500) << perspective;
    }
}

// GL 4.6 §13.5, Table 13.2: a flat input takes the provoking vertex's value,
// the last vertex of each primitive, or with glProvokingVertex(
// GL_FIRST_VERTEX_CONVENTION) the first: for triangle strip triangle i,
// vertex i + 2 or vertex i (not the vertex the odd triangles swap in).
TEST(Interpolation, TheProvokingVertexFollowsTheConvention) {
    for (bool first : {false, true}) {
        test::GlScene s(16, 16);
        s.float_target();
        s.program(
            "#version 320 es\nin vec2 pos;\nin float c;\nflat out highp float v;\n"
            "void main() { v = c; gl_Position = vec4(pos, 0.0, 1.0); }\n",
            "#version 320 es\nprecision highp float;\nflat in highp float v;\nout vec4 o;\n"
            "void main() { o = vec4(v, 0.0, 0.0, 1.0); }\n",
            {{"pos", 0}, {"c", 1}});
        if (first) s.call("glProvokingVertex", {test::Calls::u(GL_FIRST_VERTEX_CONVENTION)});
        // A strip of two triangles: (0, 1, 2) on the left, (1, 2, 3) on the right.
        s.attrib(0, 2, {-1, -1, -1, 1, 1, -1, 1, 1});
        s.attrib(1, 1, {10, 11, 12, 13});
        s.draw_arrays(GL_TRIANGLE_STRIP, 0, 4);
        EXPECT_EQ(s.pixel(2, 4)[0], first ? 10.0f : 12.0f) << first;    // triangle 0
        EXPECT_EQ(s.pixel(13, 11)[0], first ? 11.0f : 13.0f) << first;  // triangle 1
        EXPECT_TRUE(s.stats().unsupported.empty());
    }
}

// Piglit's varying-struct-interpolation and interface-blocks-simple-varying:
// a struct or block of a single member is interpolated as that member is, all
// of its components, smooth unless qualified (GLSL ES 3.00 §4.3.4 lets
// fragment inputs be structures of floating-point vectors). The block takes
// its own location, not the struct's.
TEST(Interpolation, AStructOrBlockOfOneVectorIsInterpolatedLikeTheVector) {
    test::GlScene s(8, 8);
    s.float_target();
    s.program(
        "#version 320 es\nin vec2 pos;\nstruct S { vec4 a; };\nout S st;\n"
        "out B { vec4 a; } blk;\n"
        "void main() {\n  st.a = vec4(pos * 0.5 + 0.5, 0.25, 1.0);\n"
        "  blk.a = vec4(0.25, pos * 0.5 + 0.5, 1.0);\n"
        "  gl_Position = vec4(pos, 0.0, 1.0);\n}\n",
        "#version 320 es\nprecision highp float;\nstruct S { vec4 a; };\nin S st;\n"
        "in B { vec4 a; } blk;\nout vec4 o;\n"
        "void main() { o = vec4(st.a.xy, blk.a.yz); }\n",
        {{"pos", 0}});
    s.attrib(0, 2, {-1, -1, 1, -1, -1, 1, -1, 1, 1, -1, 1, 1});
    s.draw_arrays(GL_TRIANGLES, 0, 6);
    // Pixel (3, 4)'s centre is at (3.5, 4.5) / 8 of the window.
    const func::RGBA c = s.pixel(3, 4);
    EXPECT_NEAR(c[0], 3.5f / 8, 1e-6f);
    EXPECT_NEAR(c[1], 4.5f / 8, 1e-6f);
    EXPECT_NEAR(c[2], 3.5f / 8, 1e-6f);
    EXPECT_NEAR(c[3], 4.5f / 8, 1e-6f);
    EXPECT_TRUE(s.stats().gl_errors.empty());
}
