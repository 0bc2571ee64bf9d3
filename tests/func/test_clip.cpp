// Clipping (OpenGL ES 3.2 §12.4) checked against an independent reference:
// a pixel is covered when the point of the triangle's plane that projects
// onto its centre is a convex combination of the clip-space vertices with
// w > 0 and -w <= z <= w, found by solving for the homogeneous barycentrics
// directly, with no clipping at all.

#include <gtest/gtest.h>

#include <GLES3/gl32.h>

#include <array>
#include <cmath>

#include "func/geometry.hpp"
#include "func/raster.hpp"

using namespace gpusim::func;

namespace {

constexpr int W = 48, H = 40;
const Viewport kVp{0, 0, float(W), float(H), 0, 1};

using V4 = std::array<double, 4>;

// Reference coverage; returns 1 inside, 0 outside, -1 too close to an edge to say.
int reference(const V4& a, const V4& b, const V4& c, int px, int py) {
    const double nx = (px + 0.5) / W * 2 - 1, ny = (py + 0.5) / H * 2 - 1;
    // Solve alpha a + beta b + gamma c = P with P.x = nx P.w, P.y = ny P.w and alpha + beta + gamma
    // = 1.
    double m[3][3], r[3] = {0, 0, 1};
    for (int k = 0; k < 3; ++k) {
        const V4& v = k == 0 ? a : k == 1 ? b : c;
        m[0][k] = v[0] - nx * v[3];
        m[1][k] = v[1] - ny * v[3];
        m[2][k] = 1;
    }
    auto det3 = [](double q[3][3]) {
        return q[0][0] * (q[1][1] * q[2][2] - q[1][2] * q[2][1]) -
               q[0][1] * (q[1][0] * q[2][2] - q[1][2] * q[2][0]) +
               q[0][2] * (q[1][0] * q[2][1] - q[1][1] * q[2][0]);
    };
    const double d = det3(m);
    if (std::fabs(d) < 1e-12) return 0;
    double s[3];
    for (int k = 0; k < 3; ++k) {
        double q[3][3];
        for (int i = 0; i < 3; ++i)
            for (int j = 0; j < 3; ++j) q[i][j] = j == k ? r[i] : m[i][j];
        s[k] = det3(q) / d;
    }
    const double w = s[0] * a[3] + s[1] * b[3] + s[2] * c[3];
    const double z = s[0] * a[2] + s[1] * b[2] + s[2] * c[2];
    const double eps = 1e-3;
    const double worst = std::min({s[0], s[1], s[2], w, w - z, w + z});
    if (std::fabs(std::min({s[0], s[1], s[2]})) < eps || std::fabs(w - std::fabs(z)) < eps)
        return -1;
    return worst > 0 ? 1 : 0;
}

struct Scene {
    VertexStore vs;
    Clipper clip{8.0f};
    Rasterizer r{8};
    std::vector<int> cover = std::vector<int>(W * H, 0);
    Scene() {
        vs.reset(0);
        r.set_bounds({0, 0, W, H});
    }
    uint32_t vertex(const V4& p) {
        const uint32_t id = vs.add();
        for (int k = 0; k < 4; ++k) vs.clip(id)[k] = float(p[size_t(k)]);
        return id;
    }
    void tri(const V4& a, const V4& b, const V4& c) {
        Primitive p{{vertex(a), vertex(b), vertex(c)}, 3, 0};
        std::vector<std::array<WindowVertex, 3>> out;
        bool front;
        clip.triangle(vs, p, kVp, true, 0, out, front);
        std::vector<RasterPrim> prims;
        std::vector<Quad> quads;
        for (const auto& t : out) r.triangle(t, front, 0, prims, quads);
        for (const Quad& q : quads)
            for (int k = 0; k < 4; ++k)
                if (q.cover & (1 << k)) ++cover[size_t((q.y + (k >> 1)) * W + q.x + (k & 1))];
    }
    void expect_reference(const V4& a, const V4& b, const V4& c, int* inside = nullptr) {
        int n = 0;
        for (int y = 0; y < H; ++y)
            for (int x = 0; x < W; ++x) {
                const int ref = reference(a, b, c, x, y);
                if (ref < 0) continue;
                n += ref;
                EXPECT_EQ(cover[size_t(y * W + x)], ref) << "pixel " << x << "," << y;
            }
        if (inside) *inside = n;
    }
};

}  // namespace

TEST(Clip, TriangleCrossingTheNearPlane) {
    Scene s;
    const V4 a{-0.8, -0.6, -1.5, 1.0}, b{0.9, -0.4, 0.5, 1.0},
        c{0.1, 0.9, 0.4, 1.0};  // a is in front of near
    s.tri(a, b, c);
    int inside = 0;
    s.expect_reference(a, b, c, &inside);
    EXPECT_GT(inside, 100);
    EXPECT_EQ(s.clip.stats().clipped, 1u);
    EXPECT_GE(s.clip.stats().new_vertices, 2u);
}

TEST(Clip, VertexBehindTheEye) {
    // One vertex has w < 0: projecting it without clipping would flip the
    // triangle across the screen.
    Scene s;
    const V4 a{0.2, -0.3, 0.1, 1.0}, b{0.7, 0.5, 0.3, 1.2}, c{-0.5, 0.4, -2.0, -1.0};
    s.tri(a, b, c);
    int inside = 0;
    s.expect_reference(a, b, c, &inside);
    EXPECT_GT(inside, 20);
    EXPECT_EQ(s.clip.stats().clipped, 1u);
}

TEST(Clip, HugeCoordinatesBeyondTheGuardBand) {
    Scene s;
    const V4 a{-1e6, -1e6, 0.0, 1.0}, b{1e6, -1e6, 0.0, 1.0}, c{0.0, 1e6, 0.0, 1.0};
    s.tri(a, b, c);
    int inside = 0;
    s.expect_reference(a, b, c, &inside);
    EXPECT_GT(inside, W * H / 2);
    EXPECT_EQ(s.clip.stats().clipped, 1u);
}

TEST(Clip, InsideTheGuardBandIsNotClipped) {
    // Up to 8 w beyond the viewport the scissor does the work; nothing is clipped.
    Scene s;
    const V4 a{-3.0, -0.5, 0.0, 1.0}, b{3.0, -0.5, 0.0, 1.0}, c{0.0, 2.5, 0.0, 1.0};
    s.tri(a, b, c);
    s.expect_reference(a, b, c);
    EXPECT_EQ(s.clip.stats().clipped, 0u);
}

TEST(Clip, OutsideTrianglesAreRejectedAndCullingFollowsTheWinding) {
    Scene s;
    s.tri({2, 2, 0, 1}, {3, 2, 0, 1},
          {2, 3, 0, 1});  // all beyond x = w... but inside the guard band
    s.tri({-0.5, -0.5, 2, 1}, {0.5, -0.5, 2, 1}, {0, 0.5, 2, 1});  // behind the far plane
    EXPECT_EQ(s.clip.stats().rejected, 1u);
    for (int v : s.cover) EXPECT_EQ(v, 0);

    VertexStore vs;
    vs.reset(0);
    auto add = [&](double x, double y) {
        const uint32_t id = vs.add();
        vs.clip(id)[0] = float(x);
        vs.clip(id)[1] = float(y);
        vs.clip(id)[3] = 1;
        return id;
    };
    Clipper clip;
    std::vector<std::array<WindowVertex, 3>> out;
    bool front = false;
    const Primitive ccw{{add(-0.5, -0.5), add(0.5, -0.5), add(0, 0.5)}, 3, 0};
    clip.triangle(vs, ccw, kVp, true, GL_BACK, out, front);
    EXPECT_EQ(out.size(), 1u);
    EXPECT_TRUE(front);
    out.clear();
    clip.triangle(vs, ccw, kVp, true, GL_FRONT, out, front);
    EXPECT_TRUE(out.empty());
    out.clear();
    clip.triangle(vs, ccw, kVp, false, GL_FRONT, out,
                  front);  // glFrontFace(GL_CW): now a back face
    EXPECT_EQ(out.size(), 1u);
    EXPECT_FALSE(front);
    EXPECT_EQ(clip.stats().culled, 1u);
}

TEST(Clip, LinesAndPointsAtTheBorders) {
    VertexStore vs;
    vs.reset(1);
    auto add = [&](double x, double y, float attr) {
        const uint32_t id = vs.add();
        vs.clip(id)[0] = float(x);
        vs.clip(id)[1] = float(y);
        vs.clip(id)[3] = 1;
        vs.attr(id)[0] = attr;
        return id;
    };
    Clipper clip;
    WindowVertex w[2];
    // A line from the centre to twice the viewport's width is cut at x = w.
    ASSERT_TRUE(clip.line(vs, Primitive{{add(0, 0, 0.0f), add(2, 0, 1.0f), 0}, 2, 0}, kVp, w));
    EXPECT_FLOAT_EQ(w[0].x, W / 2.0f);
    EXPECT_FLOAT_EQ(w[1].x, float(W));
    EXPECT_NEAR(vs.attr(w[1].id)[0], 0.5f, 1e-6);  // the new vertex's attribute is interpolated
    // A line entirely outside is rejected.
    EXPECT_FALSE(clip.line(vs, Primitive{{add(1.5, 0, 0), add(2, 0.5, 0), 0}, 2, 0}, kVp, w));
    // A point is kept when its centre is inside, and discarded whole otherwise.
    WindowVertex p;
    EXPECT_TRUE(clip.point(vs, Primitive{{add(0.99, 0.99, 0), 0, 0}, 1, 0}, kVp, p));
    EXPECT_FALSE(clip.point(vs, Primitive{{add(1.01, 0, 0), 0, 0}, 1, 0}, kVp, p));
}

// GL 4.6 §13.7: "the half-space corresponding to an enabled clip distance i
// is the set of points for which gl_ClipDistance[i] >= 0"; distances are
// interpolated like the other varyings and the primitive is clipped where
// one becomes negative. A disabled distance clips nothing.
TEST(Clip, UserClipDistancesClipWhereTheyAreNegative) {
    VertexStore vs;
    vs.reset(8);  // the distances at varying slots 4 .. 7
    auto add = [&](double x, double y, float d0, float d1) {
        const uint32_t id = vs.add();
        vs.clip(id)[0] = float(x);
        vs.clip(id)[1] = float(y);
        vs.clip(id)[3] = 1;
        vs.attr(id)[4] = d0;
        vs.attr(id)[5] = d1;
        return id;
    };
    Clipper clip;
    std::vector<std::array<WindowVertex, 3>> out;
    bool front = false;
    // Distance 0 is x itself: the triangle from x = -0.5 to 0.5 keeps x >= 0.
    const Primitive t{
        {add(-0.5, -0.5, -0.5f, 1), add(0.5, -0.5, 0.5f, 1), add(0.5, 0.5, 0.5f, 1)}, 3, 0};
    clip.set_user_planes(0, 4);
    clip.triangle(vs, t, kVp, true, 0, out, front);
    ASSERT_EQ(out.size(), 1u) << "disabled: not clipped";
    out.clear();
    clip.set_user_planes(1, 4);
    clip.triangle(vs, t, kVp, true, 0, out, front);
    ASSERT_FALSE(out.empty());
    for (const auto& tri : out)
        for (const auto& v : tri) {
            EXPECT_GE(v.x, W / 2.0f - 1e-4f) << "nothing left of x = 0";
            EXPECT_GE(vs.attr(v.id)[4], -1e-6f);
        }
    EXPECT_EQ(clip.stats().clipped, 1u);
    // Distance 1 negative everywhere rejects it whole, once enabled.
    const Primitive all_out{
        {add(-0.5, -0.5, 1, -1), add(0.5, -0.5, 1, -1), add(0, 0.5, 1, -2)}, 3, 0};
    out.clear();
    clip.set_user_planes(3, 4);
    clip.triangle(vs, all_out, kVp, true, 0, out, front);
    EXPECT_TRUE(out.empty());
    // A point is discarded where an enabled distance is negative; a line
    // is cut where it crosses zero.
    WindowVertex p, w[2];
    EXPECT_FALSE(clip.point(vs, Primitive{{add(0, 0, 1, -0.1f), 0, 0}, 1, 0}, kVp, p));
    EXPECT_TRUE(clip.point(vs, Primitive{{add(0, 0, 1, 0.1f), 0, 0}, 1, 0}, kVp, p));
    ASSERT_TRUE(
        clip.line(vs, Primitive{{add(-0.5, 0, -1, 1), add(0.5, 0, 1, 1), 0}, 2, 0}, kVp, w));
    EXPECT_FLOAT_EQ(w[0].x, W / 2.0f);
    EXPECT_FLOAT_EQ(w[1].x, W * 0.75f);
}

TEST(Clip, ViewportTransformWithDepthRange) {
    VertexStore vs;
    vs.reset(0);
    const uint32_t id = vs.add();
    float* c = vs.clip(id);
    c[0] = 1.0f, c[1] = -2.0f, c[2] = 1.0f, c[3] = 4.0f;  // NDC (0.25, -0.5, 0.25)
    const Viewport vp{10, 20, 100, 50, 0.2f, 0.6f};
    const WindowVertex w = Clipper::to_window(vs, id, vp);
    EXPECT_FLOAT_EQ(w.x, 10 + 50 * 1.25f);
    EXPECT_FLOAT_EQ(w.y, 20 + 25 * 0.5f);
    EXPECT_FLOAT_EQ(w.z, 0.2f + 0.4f * 0.625f);  // (n + f) / 2 + (f - n) / 2 * z_ndc
    EXPECT_FLOAT_EQ(w.inv_w, 0.25f);
}

TEST(Clip, TheViewportTransformRoundsOnceAsMesasDrawModuleDoes) {
    // GL 4.6 §13.8.1: x_w = (p_x / 2) x_d + o_x. llvmpipe applies it as one
    // fused multiply-add after the product with 1/w (draw_llvm.c), and the
    // rounding decides which pixels a line ends on: glOrtho(0, 160, ...)
    // maps x = 5.5 to the clip coordinate 0.0125f * 5.5f - 1 = -0.93124998,
    // which lands 4 ulp above the centre 5.5, not on it.
    VertexStore vs;
    vs.reset(0);
    const uint32_t id = vs.add();
    float* c = vs.clip(id);
    const float clip = 0.0125f * 5.5f - 1.0f;
    c[0] = clip, c[1] = clip, c[2] = 0.0f, c[3] = 1.0f;
    Viewport vp{0, 0, 160, 160, 0, 1};
    WindowVertex w = Clipper::to_window(vs, id, vp);
    EXPECT_EQ(w.x, std::fma(clip, 80.0f, 80.0f));
    EXPECT_GT(w.x, 5.5f);
    EXPECT_EQ(w.y, w.x);
    EXPECT_EQ(w.sy, w.y);  // the setup space is the window's, unflipped
    // A window-system framebuffer: Mesa's state tracker flips the viewport
    // (scale -80, translation 160 - 80), and y rounds in that space.
    vp.flip_height = 160;
    w = Clipper::to_window(vs, id, vp);
    EXPECT_EQ(w.sy, std::fma(clip, -80.0f, 80.0f));
    EXPECT_EQ(w.y, 160.0f - w.sy);
}
