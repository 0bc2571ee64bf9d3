// The rasterizer against OpenGL ES 3.2 §14.6.1: a pixel is covered when its
// centre lies inside the triangle, and a centre exactly on an edge shared by
// two triangles belongs to exactly one of them.

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <random>
#include <set>

#include "func/raster.hpp"

using namespace gpusim::func;

namespace {

constexpr int W = 64, H = 64;

WindowVertex wv(float x, float y, uint32_t id = 0) {
    return WindowVertex{x, y, 0.5f, 1.0f, id};
}

// How many times each pixel was covered.
struct Coverage {
    std::vector<int> count = std::vector<int>(W * H, 0);
    std::vector<RasterPrim> prims;
    std::vector<Quad> quads;
    Rasterizer r{8};
    Coverage() { r.set_bounds({0, 0, W, H}); }
    void tri(WindowVertex a, WindowVertex b, WindowVertex c) {
        quads.clear();
        r.triangle({a, b, c}, true, 0, prims, quads);
        for (const Quad& q : quads)
            for (int p = 0; p < 4; ++p)
                if (q.cover & (1 << p)) ++count[size_t((q.y + (p >> 1)) * W + q.x + (p & 1))];
    }
    int at(int x, int y) const { return count[size_t(y * W + x)]; }
};

// Whether the centre of pixel (x, y) is strictly inside the (snapped) triangle, in double
// precision.
bool strictly_inside(double ax, double ay, double bx, double by, double cx, double cy, int x,
                     int y) {
    auto snap = [](double v) { return std::round(v * 256.0) / 256.0; };
    ax = snap(ax), ay = snap(ay), bx = snap(bx), by = snap(by), cx = snap(cx), cy = snap(cy);
    const double px = x + 0.5, py = y + 0.5;
    auto e = [&](double x0, double y0, double x1, double y1) {
        return (x1 - x0) * (py - y0) - (y1 - y0) * (px - x0);
    };
    const double area = (bx - ax) * (cy - ay) - (cx - ax) * (by - ay);
    const double s = area > 0 ? 1 : -1;
    return s * e(bx, by, cx, cy) > 0 && s * e(cx, cy, ax, ay) > 0 && s * e(ax, ay, bx, by) > 0;
}

}  // namespace

TEST(Raster, SharedEdgeMeshCoversEveryPixelOnce) {
    // A jittered grid over [3.3, 60.7]^2, two triangles per cell, both
    // windings. Every pixel centre inside the hull is covered exactly once.
    std::mt19937 rng(42);
    std::uniform_real_distribution<float> jit(-1.2f, 1.2f);
    const int n = 9;
    std::vector<std::vector<std::pair<float, float>>> p(n, std::vector<std::pair<float, float>>(n));
    for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) {
            float x = 3.3f + (60.7f - 3.3f) * float(i) / float(n - 1);
            float y = 3.3f + (60.7f - 3.3f) * float(j) / float(n - 1);
            if (i > 0 && i < n - 1) x += jit(rng);
            if (j > 0 && j < n - 1) y += jit(rng);
            p[size_t(j)][size_t(i)] = {x, y};
        }
    Coverage c;
    for (int j = 0; j + 1 < n; ++j)
        for (int i = 0; i + 1 < n; ++i) {
            auto v = [&](int a, int b) {
                return wv(p[size_t(b)][size_t(a)].first, p[size_t(b)][size_t(a)].second);
            };
            if ((i + j) % 2) {
                c.tri(v(i, j), v(i + 1, j), v(i + 1, j + 1));
                c.tri(v(i, j), v(i + 1, j + 1), v(i, j + 1));
            } else {
                c.tri(v(i, j), v(i + 1, j + 1), v(i + 1, j));  // clockwise
                c.tri(v(i, j), v(i, j + 1), v(i + 1, j + 1));
            }
        }
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x) {
            const bool inside = x + 0.5 > 3.3 && x + 0.5 < 60.7 && y + 0.5 > 3.3 && y + 0.5 < 60.7;
            EXPECT_EQ(c.at(x, y), inside ? 1 : 0) << "pixel " << x << "," << y;
        }
}

TEST(Raster, FanAroundAVertexOnAPixelCentre) {
    // Twelve triangles around a vertex that sits exactly on the centre of
    // pixel (32, 32): every edge meets there, and the tie rule gives that
    // pixel to exactly one triangle.
    Coverage c;
    const float cx = 32.5f, cy = 32.5f;
    for (int k = 0; k < 12; ++k) {
        const double a0 = 2 * M_PI * k / 12, a1 = 2 * M_PI * (k + 1) / 12;
        c.tri(wv(cx, cy), wv(cx + 20 * float(std::cos(a0)), cy + 20 * float(std::sin(a0))),
              wv(cx + 20 * float(std::cos(a1)), cy + 20 * float(std::sin(a1))));
    }
    EXPECT_EQ(c.at(32, 32), 1);
    for (int y = 20; y < 45; ++y)
        for (int x = 20; x < 45; ++x) {
            const double dx = x + 0.5 - cx, dy = y + 0.5 - cy;
            if (dx * dx + dy * dy < 15 * 15) {
                EXPECT_EQ(c.at(x, y), 1) << x << "," << y;
            }
        }
}

TEST(Raster, TopLeftRuleOnEdgesThroughPixelCentres) {
    // An axis-aligned rectangle whose edges pass through pixel centres
    // (x = 10.5 and 20.5, y = 10.5 and 20.5), drawn as two triangles. In
    // y-up window coordinates the left and top edges own their centres.
    Coverage c;
    c.tri(wv(10.5f, 10.5f), wv(20.5f, 10.5f), wv(20.5f, 20.5f));
    c.tri(wv(10.5f, 10.5f), wv(20.5f, 20.5f), wv(10.5f, 20.5f));
    for (int y = 8; y < 23; ++y)
        for (int x = 8; x < 23; ++x) {
            const bool covered = x >= 10 && x < 20 && y > 10 && y <= 20;
            EXPECT_EQ(c.at(x, y), covered ? 1 : 0) << x << "," << y;
        }
}

// Into a framebuffer object Mesa's rasterizers give the centres on left and
// bottom edges to the primitive (their y-down top-left rule, unflipped;
// piglit's shader_runner -fbo on llvmpipe shows it), the same rectangle
// owning its row at y = 10.5 and not the one at 20.5; a mesh still covers
// every pixel once.
TEST(Raster, BottomLeftRuleForFramebufferObjects) {
    Coverage c;
    c.r.set_bottom_left(true);
    c.tri(wv(10.5f, 10.5f), wv(20.5f, 10.5f), wv(20.5f, 20.5f));
    c.tri(wv(10.5f, 10.5f), wv(20.5f, 20.5f), wv(10.5f, 20.5f));
    for (int y = 8; y < 23; ++y)
        for (int x = 8; x < 23; ++x) {
            const bool covered = x >= 10 && x < 20 && y >= 10 && y < 20;
            EXPECT_EQ(c.at(x, y), covered ? 1 : 0) << x << "," << y;
        }
    Coverage mesh;
    mesh.r.set_bottom_left(true);
    for (int k = 0; k < 4; ++k) {
        const float x0 = 4.5f + 8.0f * float(k), x1 = x0 + 8.0f;
        mesh.tri(wv(x0, 4.5f), wv(x1, 4.5f), wv(x1, 12.5f));
        mesh.tri(wv(x0, 4.5f), wv(x1, 12.5f), wv(x0, 12.5f));
    }
    for (int y = 4; y < 12; ++y)
        for (int x = 4; x < 36; ++x) EXPECT_EQ(mesh.at(x, y), 1) << x << "," << y;
}

TEST(Raster, SliversAndDegenerateTriangles) {
    Coverage c;
    c.tri(wv(5, 5), wv(40, 40), wv(22.5f, 22.5f));  // collinear: zero area
    c.tri(wv(7, 7), wv(7, 7), wv(30, 9));           // two equal vertices
    for (int v : c.count) EXPECT_EQ(v, 0);
    EXPECT_EQ(c.r.stats().triangles, 0u);
    // A long thin sliver: exactly the centres strictly inside it.
    const double ax = 1.1, ay = 2.0, bx = 62.7, by = 50.3, cx = 62.9, cy = 51.4;
    c.tri(wv(float(ax), float(ay)), wv(float(bx), float(by)), wv(float(cx), float(cy)));
    int expected = 0, got = 0;
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x) {
            const bool in = strictly_inside(ax, ay, bx, by, cx, cy, x, y);
            expected += in;
            got += c.at(x, y);
            if (in) {
                EXPECT_EQ(c.at(x, y), 1) << x << "," << y;
            }
        }
    EXPECT_EQ(got, expected);
    EXPECT_GT(expected, 0);
}

TEST(Raster, QuadsCarryDepthAndPrimitivesTheirAttributePlanes) {
    std::vector<RasterPrim> prims;
    std::vector<Quad> quads;
    Rasterizer r(8);
    r.set_bounds({0, 0, W, H});
    WindowVertex a{0, 0, 0.0f, 1, 0}, b{64, 0, 1.0f, 1, 1}, d{0, 64, 0.5f, 1, 2};
    r.triangle({a, b, d}, true, 2, prims, quads);
    ASSERT_FALSE(quads.empty());
    ASSERT_EQ(prims.size(), 1u);
    // Counter-clockwise with y up is clockwise in llvmpipe's y-down setup
    // space: set up from (v1, v0, v2).
    const PlaneSetup& s = prims[0].setup;
    EXPECT_EQ(s.id, (std::array<uint32_t, 3>{1, 0, 2}));
    // An input that is 1 at b and 0 elsewhere is x / 64 at each pixel centre,
    // one that is 1 at d is y / 64 (the planes are over pixel indices, the
    // half pixel folded into a0).
    auto value = [&](uint32_t at_b, uint32_t at_d) {
        float v[3];
        for (size_t i = 0; i < 3; ++i)
            v[i] = s.id[i] == 1 ? float(at_b) : s.id[i] == 2 ? float(at_d) : 0.0f;
        return make_plane(s, v[0], v[1], v[2]);
    };
    const Plane px = value(1, 0), py = value(0, 1);
    for (const Quad& q : quads) {
        for (int p = 0; p < 4; ++p) {
            const int ix = q.x + (p & 1), iy = q.y + (p >> 1);
            const float x = float(ix) + 0.5f, y = float(iy) + 0.5f;
            EXPECT_NEAR(px.at(float(ix), float(iy)), x / 64, 1e-6) << x << "," << y;
            EXPECT_NEAR(py.at(float(ix), float(iy)), y / 64, 1e-6);
            EXPECT_NEAR(q.z[p], x / 64 + 0.5f * y / 64, 1e-6);
        }
        EXPECT_EQ(q.x % 2, 0);
        EXPECT_EQ(q.y % 2, 0);
    }
    EXPECT_NEAR(prims[0].dzdx, 1.0f / 64, 1e-7);
    EXPECT_NEAR(prims[0].dzdy, 0.5f / 64, 1e-7);

    // A window-system framebuffer's setup space runs y down: the same
    // triangle is counter-clockwise there and keeps its order, and row iy is
    // setup row H - 1 - iy.
    prims.clear();
    quads.clear();
    r.set_setup_space(H, false);
    r.triangle({a, b, d}, true, 2, prims, quads);
    ASSERT_EQ(prims.size(), 1u);
    EXPECT_EQ(prims[0].setup.id, (std::array<uint32_t, 3>{0, 1, 2}));
    const Plane fy = make_plane(prims[0].setup, 0, 0, 1);
    EXPECT_NEAR(fy.at(3, float(H - 1 - 5)), 5.5f / 64, 1e-6);
    // With the first-vertex convention, a clockwise triangle is set up from (v0, v2, v1).
    prims.clear();
    quads.clear();
    r.set_setup_space(0, true);
    r.triangle({a, b, d}, true, 0, prims, quads);
    EXPECT_EQ(prims[0].setup.id, (std::array<uint32_t, 3>{0, 2, 1}));
}

TEST(Raster, BoundsClipTheTriangle) {
    Coverage c;
    c.r.set_bounds({10, 12, 20, 30});
    c.tri(wv(-100, -100), wv(200, -100), wv(0, 300));
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x)
            EXPECT_EQ(c.at(x, y), x >= 10 && x < 20 && y >= 12 && y < 30 ? 1 : 0) << x << "," << y;
}

TEST(Raster, LinesAndPoints) {
    Coverage c;
    // A point of size 4 centred at (30, 30) covers the 4x4 centres around it.
    c.quads.clear();
    c.r.point(wv(30.0f, 30.0f), 4.0f, c.prims, c.quads);
    int n = 0;
    for (const Quad& q : c.quads)
        for (int p = 0; p < 4; ++p)
            if (q.cover & (1 << p)) {
                const int x = q.x + (p & 1), y = q.y + (p >> 1);
                EXPECT_TRUE(x >= 28 && x < 32 && y >= 28 && y < 32) << x << "," << y;
                ++n;
            }
    EXPECT_EQ(n, 16);
    // A horizontal width-1 line from x = 5 to x = 25 at y = 40.3 lights one
    // row, one fragment per column.
    c.quads.clear();
    c.r.line(wv(5.0f, 40.3f), wv(25.0f, 40.3f), 1.0f, 0, c.prims, c.quads);
    std::map<int, int> per_column;
    for (const Quad& q : c.quads)
        for (int p = 0; p < 4; ++p)
            if (q.cover & (1 << p)) {
                EXPECT_EQ(q.y + (p >> 1), 40);
                ++per_column[q.x + (p & 1)];
            }
    EXPECT_EQ(per_column.size(), 20u);
    for (auto [x, k] : per_column) EXPECT_EQ(k, 1) << x;
}

namespace {

// The pixels a line covers, as (x, y) pairs, with the rasterizer set as the
// driver sets it for a framebuffer object (left and bottom edges own their
// centres; the setup space is window coordinates).
std::set<std::pair<int, int>> line_pixels(WindowVertex a, WindowVertex b, float width = 1.0f,
                                          int flip_height = 0) {
    Rasterizer r{8};
    r.set_bounds({0, 0, W, H});
    r.set_bottom_left(true);
    r.set_setup_space(flip_height, false);
    std::vector<RasterPrim> prims;
    std::vector<Quad> quads;
    r.line(a, b, width, 0, prims, quads);
    std::set<std::pair<int, int>> px;
    for (const Quad& q : quads)
        for (int p = 0; p < 4; ++p)
            if (q.cover & (1 << p)) {
                EXPECT_TRUE(px.insert({q.x + (p & 1), q.y + (p >> 1)}).second) << "a pixel twice";
            }
    return px;
}

std::set<std::pair<int, int>> run(int x0, int x1, int y0, int y1) {
    std::set<std::pair<int, int>> s;
    for (int x = x0; x <= x1; ++x)
        for (int y = y0; y <= y1; ++y) s.insert({x, y});
    return s;
}

}  // namespace

TEST(Raster, ALineLeavesTheDiamondItStartsInAndNotTheOneItEndsIn) {
    // GL 2.1 §3.4.1 (GL 4.6 §14.5.1): "a fragment is produced for each pixel
    // whose diamond R_f = {(x, y) | |x - x_f| + |y - y_f| < 1/2} the segment
    // exits", so a segment from centre to centre covers its start and not its
    // end, whichever way it runs (the "diamond-exit" rule).
    EXPECT_EQ(line_pixels(wv(10.5f, 20.5f), wv(20.5f, 20.5f)), run(10, 19, 20, 20));
    EXPECT_EQ(line_pixels(wv(20.5f, 20.5f), wv(10.5f, 20.5f)), run(11, 20, 20, 20));
    EXPECT_EQ(line_pixels(wv(10.5f, 10.5f), wv(10.5f, 20.5f)), run(10, 10, 10, 19));
    // Mesa 22.3's llvmpipe, the reference, guesses what its unmoved
    // parallelogram covers from the side of the centre an endpoint lies on;
    // a y-major segment that leaves a centre downwards then loses its start
    // as well as its end. That is what the references show (piglit's
    // gl-1.1-drawarrays-vertex-count line strips), so it is what we draw.
    EXPECT_EQ(line_pixels(wv(10.5f, 20.5f), wv(10.5f, 10.5f)), run(10, 10, 11, 19));
    // Endpoints inside a diamond but off its centre: the start's pixel is
    // produced, the end's is not.
    EXPECT_EQ(line_pixels(wv(10.2f, 20.6f), wv(15.8f, 20.6f)), run(10, 14, 20, 20));
    EXPECT_EQ(line_pixels(wv(15.8f, 20.6f), wv(10.2f, 20.6f)), run(11, 15, 20, 20));
    // An endpoint outside every diamond (on the corner between four
    // centres): the segment exits the diamond it crosses first.
    EXPECT_EQ(line_pixels(wv(10.0f, 20.3f), wv(16.0f, 20.3f)), run(10, 15, 20, 20));
    // A strip's segments meet without a gap or a pixel twice.
    auto a = line_pixels(wv(10.5f, 10.5f), wv(20.5f, 10.5f));
    auto b = line_pixels(wv(20.5f, 10.5f), wv(20.5f, 20.5f));
    for (const auto& p : b) EXPECT_FALSE(a.count(p)) << p.first << "," << p.second;
    EXPECT_TRUE(a.count({10, 10}) && b.count({20, 10}) && !b.count({20, 20}));
}

TEST(Raster, AWideLineIsAParallelogramRoundWidthAcrossItsMinorAxis) {
    // GL 2.1 §3.4.2: a non-antialiased line of width w > 1 is the set of
    // fragments of round(w) one-pixel segments offset along the minor axis:
    // a column of round(w) fragments for each x of an x-major line.
    const auto px = line_pixels(wv(10.5f, 30.5f), wv(30.5f, 35.5f), 3.0f);
    std::map<int, std::set<int>> columns;
    for (const auto& [x, y] : px) columns[x].insert(y);
    ASSERT_EQ(columns.size(), 20u);
    for (const auto& [x, ys] : columns) {
        EXPECT_EQ(ys.size(), 3u) << x;
        EXPECT_EQ(*ys.rbegin() - *ys.begin(), 2) << x;  // contiguous
    }
    EXPECT_EQ(line_pixels(wv(10.5f, 30.5f), wv(30.5f, 30.5f), 2.4f).size(), 40u);  // round(2.4) = 2
}

TEST(Raster, ALinesInputsVaryAlongItsMajorAxisOnly) {
    // GL 2.1 §3.4.1: t = ((x_f - x_a)(x_b - x_a) + (y_f - y_a)(y_b - y_a)) / |b - a|^2
    // for the fragment's centre; Mesa (and the GL 4.6 §14.5.1 wide-line
    // formula) measure it along the major axis, so every fragment of a
    // column shares it.
    Rasterizer r{8};
    r.set_bounds({0, 0, W, H});
    r.set_bottom_left(true);
    std::vector<RasterPrim> prims;
    std::vector<Quad> quads;
    WindowVertex a = wv(10.5f, 20.5f, 0), b = wv(30.5f, 25.5f, 1);
    a.z = 0.25f, b.z = 0.75f;
    r.line(a, b, 3.0f, 0, prims, quads);
    ASSERT_FALSE(quads.empty());
    for (const Quad& q : quads)
        for (int p = 0; p < 4; ++p) {
            if (!(q.cover & (1 << p))) continue;
            const int x = q.x + (p & 1), y = q.y + (p >> 1);
            const PlaneSetup& s = prims[q.prim].setup;
            EXPECT_EQ(s.id[0], 0u);
            EXPECT_EQ(s.id[1], 1u);
            // The interpolated value of an input that is 0 at a and 1 at b.
            const float t = make_plane(s, 0.0f, 1.0f, 1.0f).at(float(x), float(y));
            EXPECT_NEAR(t, (float(x) + 0.5f - 10.5f) / 20.0f, 1e-5f) << x << "," << y;
            EXPECT_NEAR(q.z[p], 0.25f + 0.5f * t, 1e-6f) << x << "," << y;
        }
}

TEST(Raster, AWindowLineChoosesItsEndsInTheFlippedSetupSpace) {
    // On a window-system framebuffer Mesa's state tracker flips y, so the
    // setup space runs down from the top; the viewport transform rounds y
    // there (WindowVertex::sy). A segment up the window from centre to
    // centre runs down in that space: llvmpipe's guess leaves its start on
    // the parallelogram's edge, as above, but there Mesa asks for the
    // bottom edge rule, which owns it. Both directions cover the start and
    // not the end, as the specification says.
    const int h = 40;
    WindowVertex a = wv(10.5f, 10.5f), b = wv(10.5f, 20.5f);
    a.sy = float(h) - a.y, b.sy = float(h) - b.y;
    EXPECT_EQ(line_pixels(a, b, 1.0f, h), run(10, 10, 10, 19));
    EXPECT_EQ(line_pixels(b, a, 1.0f, h), run(10, 10, 11, 20));
}
