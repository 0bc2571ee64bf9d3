// The tessellation primitive generator against the OpenGL 4.6 specification,
// section 11.2.2 "Tessellation Primitive Generation".

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <random>
#include <set>
#include <tuple>

#include "func/tessellator.hpp"

namespace gpusim::func {
namespace {

const TessSpacing kSpacings[] = {TessSpacing::Equal, TessSpacing::FractionalOdd,
                                 TessSpacing::FractionalEven};
const float kLevels[] = {1.0f, 2.0f, 3.0f, 4.5f, 7.9f, 64.0f};

TessParams params(TessDomain d, TessSpacing s, float level) {
    TessParams p;
    p.domain = d;
    p.spacing = s;
    for (float& o : p.outer) o = level;
    for (float& i : p.inner) i = level;
    return p;
}

// "If equal_spacing is used, the floating-point tessellation level is first
// clamped to [1, max]... The result is rounded up to the nearest integer n";
// "If fractional_even_spacing is used, the tessellation level is first clamped
// to [2, max] and then rounded up to the nearest even integer n. If
// fractional_odd_spacing is used, the tessellation level is clamped to
// [1, max - 1] and then rounded up to the nearest odd integer n."
TEST(Tessellator, LevelsClampAndRoundAsTheSpecificationSays) {
    const std::map<TessSpacing, std::vector<int>> want = {
        {TessSpacing::Equal, {1, 2, 3, 5, 8, 64}},
        {TessSpacing::FractionalOdd, {1, 3, 3, 5, 9, 63}},
        {TessSpacing::FractionalEven, {2, 2, 4, 6, 8, 64}},
    };
    for (const auto& [s, ns] : want)
        for (size_t i = 0; i < std::size(kLevels); ++i)
            EXPECT_EQ(subdivide(kLevels[i], s, 64).segments, ns[i]) << kLevels[i];
    EXPECT_EQ(subdivide(0.2f, TessSpacing::Equal, 64).segments, 1);
    EXPECT_EQ(subdivide(-3.0f, TessSpacing::FractionalEven, 64).segments, 2);
    EXPECT_EQ(subdivide(1000.0f, TessSpacing::Equal, 64).segments, 64);
    EXPECT_EQ(subdivide(64.0f, TessSpacing::FractionalOdd, 64).clamped, 63.0f);
}

// Equal spacing: "n segments of equal length". Fractional: "n - 2 segments of
// equal length, and two additional segments of equal length that are
// typically shorter... When n - f is zero, the additional segments will have
// equal length to the other segments. As n - f approaches 2.0, the relative
// length of the additional segments approaches zero. The two additional
// segments must be placed symmetrically on opposite sides of the subdivided
// edge." Where they go is left to the implementation; ours places them as
// Mesa's tessellator does (see tessellator.hpp), in 16.16 fixed point, so the
// long segments agree to its rounding.
TEST(Tessellator, EdgeSegmentsHaveTheSpecifiedLengths) {
    const auto e = subdivide(5.0f, TessSpacing::Equal, 64);
    for (int i = 0; i <= 5; ++i) EXPECT_FLOAT_EQ(e.points[size_t(i)], float(i) / 5.0f);
    for (TessSpacing s : {TessSpacing::FractionalOdd, TessSpacing::FractionalEven}) {
        for (float f = 6.99f; f > 3.0f; f -= 0.37f) {
            const auto d = subdivide(f, s, 64);
            const int n = d.segments;
            ASSERT_EQ(size_t(n) + 1, d.points.size());
            std::vector<float> len;
            for (int i = 0; i < n; ++i)
                len.push_back(d.points[size_t(i) + 1] - d.points[size_t(i)]);
            std::vector<float> sorted = len;
            std::sort(sorted.begin(), sorted.end());
            EXPECT_EQ(sorted[0], sorted[1]) << "the two short segments are equal, f " << f;
            for (size_t i = 3; i < sorted.size(); ++i)
                EXPECT_NEAR(sorted[i], sorted[2], 6.0f / 65536.0f)
                    << "the n - 2 long segments are equal, f " << f;
            EXPECT_LE(sorted[0], sorted[2]) << "the additional segments are not longer";
            for (int i = 0; i <= n; ++i)
                EXPECT_EQ(d.points[size_t(i)], 1.0f - d.points[size_t(n - i)])
                    << "exactly symmetric";
            for (int i = 0; i < n; ++i) EXPECT_GT(len[size_t(i)], 0.0f);
        }
        const auto whole = subdivide(s == TessSpacing::FractionalOdd ? 5.0f : 6.0f, s, 64);
        for (size_t i = 1; i < whole.points.size(); ++i)
            EXPECT_NEAR(whole.points[i] - whole.points[i - 1], 1.0f / float(whole.segments), 1e-4f)
                << "n - f = 0: all equal";
    }
    // The relative length falls monotonically as n - f grows, towards 0 as it
    // approaches 2, for both fractional spacings (n = 5 and n = 6 throughout).
    for (TessSpacing s : {TessSpacing::FractionalOdd, TessSpacing::FractionalEven}) {
        float prev = 2.0f;
        const float top = s == TessSpacing::FractionalOdd ? 5.0f : 6.0f;
        for (float f = top; f > top - 1.95f; f -= 0.25f) {
            const auto d = subdivide(f, s, 64);
            ASSERT_EQ(d.segments, int(top));
            std::vector<float> len;
            for (int i = 0; i < d.segments; ++i)
                len.push_back(d.points[size_t(i) + 1] - d.points[size_t(i)]);
            std::sort(len.begin(), len.end());
            const float rel = len[0] / len.back();
            EXPECT_LT(rel, prev) << "f " << f;
            prev = rel;
        }
        EXPECT_LT(prev, 0.1f) << "close to zero as n - f nears 2";
    }
    // Worked by hand: fractional even at 6.3 has f / 2 = 3.15 between 3 and 4;
    // the half edge's points 1..3 move 15% of the way from their places at
    // 6 segments (k / 6) to those at 8 (k / 8), and the middle point (the
    // split point of floor 3) stays at 1/2, so the two short segments meet
    // there: 0, 0.16042, 0.32083, 0.48125, 0.5, then the mirror image.
    const auto h = subdivide(6.3f, TessSpacing::FractionalEven, 64);
    ASSERT_EQ(h.points.size(), 9u);
    const float want[] = {0.0f, 0.160416f, 0.320832f, 0.481248f, 0.5f};
    for (int i = 0; i < 5; ++i) EXPECT_NEAR(h.points[size_t(i)], want[i], 2e-5f) << i;
    // Fractional odd at 7.9: f / 2 = 3.95, and the odd offset of 1/2 makes the
    // half edge 4.45, between 4 and 5 (7 and 9 segments); the point the
    // ceiling adds follows number 3 (floor 4 less one, 3, with its top bit
    // cleared, doubled, plus one): points up to 3 keep their index on the
    // 7-segment edge, point 4 takes index 3 there.
    const auto o = subdivide(7.9f, TessSpacing::FractionalOdd, 64);
    ASSERT_EQ(o.points.size(), 10u);
    EXPECT_NEAR(o.points[3], 0.55f * 3.0f / 7.0f + 0.45f * 3.0f / 9.0f, 2e-5f);
    EXPECT_NEAR(o.points[4], 0.55f * 3.0f / 7.0f + 0.45f * 4.0f / 9.0f, 2e-5f);
    EXPECT_EQ(o.points[5], 1.0f - o.points[4]);
}

// Counts from the specification's construction: concentric triangles of n,
// n - 2, ... segments (a point when that reaches zero) for triangles; an
// (m x n) grid whose outer ring is redone at the outer levels for quads; n
// lines of m segments for isolines.
struct Counts {
    size_t points, prims;
};
Counts expected(TessDomain d, TessSpacing s, float level) {
    int n = subdivide(level, s, 64).segments;
    if (d == TessDomain::Isolines) {
        const int lines = subdivide(level, TessSpacing::Equal, 64).segments;
        return {size_t(lines) * size_t(n + 1), size_t(lines) * size_t(n)};
    }
    if (n == 1) return d == TessDomain::Quads ? Counts{4, 2} : Counts{3, 1};
    if (d == TessDomain::Quads) return {size_t((n - 1) * (n - 1) + 4 * n), size_t(2 * n * n)};
    size_t points = 3 * size_t(n), prims = 0;
    int outer_segs = n;  // the ring outside: its segments per edge
    for (int k = 1;; ++k) {
        const int segs = n - 2 * k;
        if (segs <= 0) {
            points += 1;
            prims += 3 * size_t(outer_segs);
            break;
        }
        points += 3 * size_t(segs);
        prims += 3 * size_t(outer_segs + segs);
        if (segs == 1) {
            prims += 1;
            break;
        }
        outer_segs = segs;
    }
    return {points, prims};
}

TEST(Tessellator, PointAndPrimitiveCountsForEveryDomainSpacingAndLevel) {
    for (TessDomain d : {TessDomain::Triangles, TessDomain::Quads, TessDomain::Isolines})
        for (TessSpacing s : kSpacings)
            for (float l : kLevels) {
                const TessOutput o = tessellate(params(d, s, l));
                const Counts c = expected(d, s, l);
                EXPECT_FALSE(o.discarded);
                EXPECT_EQ(o.coords.size(), c.points) << int(d) << " " << int(s) << " level " << l;
                EXPECT_EQ(o.primitives(), c.prims) << int(d) << " " << int(s) << " level " << l;
            }
    // Hand-counted cases: quads at 3 is a 4x4 grid of 18 triangles; a
    // triangle at 2 is six around the centre; at 3 twelve around an inner one.
    EXPECT_EQ(tessellate(params(TessDomain::Quads, TessSpacing::Equal, 3)).primitives(), 18u);
    EXPECT_EQ(tessellate(params(TessDomain::Triangles, TessSpacing::Equal, 2)).coords.size(), 7u);
    EXPECT_EQ(tessellate(params(TessDomain::Triangles, TessSpacing::Equal, 3)).primitives(), 13u);
    EXPECT_EQ(tessellate(params(TessDomain::Triangles, TessSpacing::Equal, 1)).primitives(), 1u);
}

double signed_area(const TessOutput& o, size_t t) {
    const TessCoord &p = o.coords[o.indices[3 * t]], &q = o.coords[o.indices[3 * t + 1]],
                    &r = o.coords[o.indices[3 * t + 2]];
    return 0.5 * (double(p.u) * q.v - double(q.u) * p.v + double(q.u) * r.v - double(r.u) * q.v +
                  double(r.u) * p.v - double(p.u) * r.v);
}

bool on_boundary(TessDomain d, const TessCoord& a, const TessCoord& b) {
    auto both = [&](auto f) { return f(a) && f(b); };
    const float e = 1e-6f;
    if (d == TessDomain::Triangles)
        return both([&](const TessCoord& c) { return c.u < e; }) ||
               both([&](const TessCoord& c) { return c.v < e; }) ||
               both([&](const TessCoord& c) { return 1.0f - c.u - c.v < e; });
    return both([&](const TessCoord& c) { return c.u < e; }) ||
           both([&](const TessCoord& c) { return c.v < e; }) ||
           both([&](const TessCoord& c) { return c.u > 1 - e; }) ||
           both([&](const TessCoord& c) { return c.v > 1 - e; });
}

// "The set of triangles produced will completely cover the domain, and no
// portion of the domain will be covered by multiple triangles", and "the
// order of the vertices in each generated triangle will be either all
// clockwise or all counter-clockwise, according to the vertex order layout
// declaration".
void check_triangulation(const TessParams& p, const std::string& what) {
    const TessOutput o = tessellate(p);
    ASSERT_EQ(o.prim, TessOutput::Prim::Triangles);
    double area = 0;
    std::map<std::pair<uint32_t, uint32_t>, int> edges;
    // An inner level of 1 + epsilon under fractional odd spacing makes an
    // inner ring of (nearly) zero size: its triangles may have no area in 16.16
    // fixed point, which covers nothing twice. Every other tessellation has
    // none.
    const bool epsilon_ring = p.spacing == TessSpacing::FractionalOdd &&
                              (subdivide(p.inner[0], p.spacing, p.max_level).clamped < 1.0001f ||
                               (p.domain == TessDomain::Quads &&
                                subdivide(p.inner[1], p.spacing, p.max_level).clamped < 1.0001f));
    for (size_t t = 0; t < o.primitives(); ++t) {
        const double a = signed_area(o, t);
        if (!(epsilon_ring && a == 0.0)) {
            EXPECT_GT(std::fabs(a), 0.0) << what << ": no degenerate triangles";
            EXPECT_EQ(a > 0, !p.cw) << what << ": triangle " << t << " winding";
        }
        area += std::fabs(a);
        for (int k = 0; k < 3; ++k) {
            uint32_t x = o.indices[3 * t + size_t(k)], y = o.indices[3 * t + size_t((k + 1) % 3)];
            ++edges[{std::min(x, y), std::max(x, y)}];
        }
    }
    EXPECT_NEAR(area, p.domain == TessDomain::Triangles ? 0.5 : 1.0, 1e-5)
        << what << ": the domain covered once";
    size_t boundary = 0;
    for (const auto& [e, n] : edges) {
        EXPECT_LE(n, 2) << what << ": an edge shared by more than two triangles";
        if (n == 1) {
            ++boundary;
            EXPECT_TRUE(on_boundary(p.domain, o.coords[e.first], o.coords[e.second]))
                << what << ": a hole inside the domain";
        }
    }
    // Euler's formula for a triangulated disk: V - E + F = 1.
    EXPECT_EQ(int64_t(o.coords.size()) - int64_t(edges.size()) + int64_t(o.primitives()), 1)
        << what;
    for (const auto& c : o.coords) {
        EXPECT_GE(c.u, 0.0f);
        EXPECT_GE(c.v, 0.0f);
        EXPECT_LE(c.u, 1.0f);
        EXPECT_LE(c.v, 1.0f);
        if (p.domain == TessDomain::Triangles) {
            EXPECT_NEAR(c.u + c.v + c.w, 1.0f, 1e-6f) << what;
        }
    }
}

TEST(Tessellator, EveryTessellationIsAWatertightTriangulationOfItsDomain) {
    std::mt19937 rng(12345);
    std::uniform_real_distribution<float> level(0.5f, 20.0f);
    for (TessDomain d : {TessDomain::Triangles, TessDomain::Quads})
        for (TessSpacing s : kSpacings) {
            for (float l : kLevels)
                check_triangulation(params(d, s, l), "uniform " + std::to_string(l));
            for (int i = 0; i < 60; ++i) {
                TessParams p = params(d, s, 1);
                for (float& o : p.outer) o = level(rng);
                for (float& in : p.inner) in = level(rng);
                p.cw = i % 2;
                check_triangulation(p, "case " + std::to_string(i) + " domain " +
                                           std::to_string(int(d)) + " spacing " +
                                           std::to_string(int(s)));
            }
            // Inner levels at one with outer levels above: "treated as though
            // it were originally specified as 1 + epsilon".
            TessParams p = params(d, s, 1);
            p.outer[1] = 5;
            check_triangulation(p, "inner one");
        }
}

std::set<std::tuple<float, float, float>> point_set(const TessOutput& o, bool rounded) {
    std::set<std::tuple<float, float, float>> s;
    auto r = [&](float x) { return rounded ? std::round(x * 1e5f) / 1e5f : x; };
    for (const auto& c : o.coords) s.insert({r(c.u), r(c.v), r(c.w)});
    return s;
}

TEST(Tessellator, SymmetricLevelsGiveSymmetricPatterns) {
    for (TessSpacing s : kSpacings)
        for (float l : {2.0f, 3.3f, 4.5f, 7.9f}) {
            // Triangles with equal outer levels: the pattern maps onto itself
            // under (u, v, w) -> (v, w, u).
            TessOutput t = tessellate(params(TessDomain::Triangles, s, l));
            auto a = point_set(t, true);
            std::set<std::tuple<float, float, float>> b;
            for (const auto& [u, v, w] : a) b.insert({v, w, u});
            EXPECT_EQ(a, b) << "triangles, level " << l;
            // Quads with outer[0] == outer[2]: symmetric under u -> 1 - u.
            TessParams p = params(TessDomain::Quads, s, l);
            p.outer[1] = p.outer[3] = l + 1.7f;
            p.inner[1] = l + 0.6f;
            TessOutput q = tessellate(p);
            auto qa = point_set(q, true);
            std::set<std::tuple<float, float, float>> qb;
            for (const auto& [u, v, w] : qa)
                qb.insert({std::round((1.0f - u) * 1e5f) / 1e5f, v, w});
            EXPECT_EQ(qa, qb) << "quads, level " << l;
        }
}

// The edges of a tessellation's triangles, as unordered pairs of rounded
// domain points.
std::set<std::pair<std::tuple<float, float>, std::tuple<float, float>>> edge_set(
    const TessOutput& o) {
    std::set<std::pair<std::tuple<float, float>, std::tuple<float, float>>> s;
    auto pt = [&](uint32_t i) {
        return std::tuple<float, float>{std::round(o.coords[i].u * 1e4f) / 1e4f,
                                        std::round(o.coords[i].v * 1e4f) / 1e4f};
    };
    for (size_t t = 0; t + 2 < o.indices.size(); t += 3)
        for (int k = 0; k < 3; ++k) {
            auto a = pt(o.indices[t + size_t(k)]), b = pt(o.indices[t + size_t((k + 1) % 3)]);
            s.insert(a < b ? std::pair{a, b} : std::pair{b, a});
        }
    return s;
}

bool has_edge(const TessOutput& o, float u0, float v0, float u1, float v1) {
    auto r = [](float x) { return std::round(x * 1e4f) / 1e4f; };
    std::tuple<float, float> a{r(u0), r(v0)}, b{r(u1), r(v1)};
    return edge_set(o).count(a < b ? std::pair{a, b} : std::pair{b, a}) > 0;
}

// Section 11.2.2 leaves the triangulation to the implementation ("the
// rectangular region between the inner rectangle and the outer edges is
// filled in an implementation-dependent manner"); we follow Mesa's
// tessellator, whose concentric rings llvmpipe draws, because a displaced
// surface shows which points are joined.
TEST(Tessellator, QuadsAreConcentricRingsJoinedAsMesaJoinsThem) {
    // Every level one: two triangles split along (1, 0)-(0, 1).
    TessOutput one = tessellate(params(TessDomain::Quads, TessSpacing::Equal, 1.0f));
    ASSERT_EQ(one.primitives(), 2u);
    EXPECT_TRUE(has_edge(one, 1, 0, 0, 1));
    EXPECT_FALSE(has_edge(one, 0, 0, 1, 1));
    // Levels 4: the second ring closes on the centre, a fan of 8 triangles
    // (a grid would join only 4 of the inner 8 to it).
    TessOutput four = tessellate(params(TessDomain::Quads, TessSpacing::Equal, 4.0f));
    ASSERT_EQ(four.primitives(), 32u);
    int at_centre = 0;
    for (size_t t = 0; t < four.indices.size(); t += 3)
        for (size_t k = 0; k < 3; ++k) {
            const TessCoord& c = four.coords[four.indices[t + k]];
            at_centre += c.u == 0.5f && c.v == 0.5f;
        }
    EXPECT_EQ(at_centre, 8);
    // Levels 6: from ring 1 (v = 1/6) to ring 2 (v = 2/6) along v = 0, the
    // quads' diagonals mirror about the middle: (1/3, 1/6)-(1/2, 1/3) in the
    // first half, (1/2, 1/3)-(2/3, 1/6) in the second.
    TessOutput six = tessellate(params(TessDomain::Quads, TessSpacing::Equal, 6.0f));
    EXPECT_TRUE(has_edge(six, 2 / 6.0f, 1 / 6.0f, 3 / 6.0f, 2 / 6.0f));
    EXPECT_TRUE(has_edge(six, 3 / 6.0f, 2 / 6.0f, 4 / 6.0f, 1 / 6.0f));
    EXPECT_FALSE(has_edge(six, 3 / 6.0f, 1 / 6.0f, 4 / 6.0f, 2 / 6.0f));
    // Levels 3 (odd): the rings leave one quad in the middle, split from
    // (1/3, 2/3) to (2/3, 1/3).
    TessOutput three = tessellate(params(TessDomain::Quads, TessSpacing::Equal, 3.0f));
    EXPECT_TRUE(has_edge(three, 1 / 3.0f, 2 / 3.0f, 2 / 3.0f, 1 / 3.0f));
    EXPECT_FALSE(has_edge(three, 1 / 3.0f, 1 / 3.0f, 2 / 3.0f, 2 / 3.0f));
}

// The border meets the first inner ring by the reference design's
// transition: outer level 5 against inner level 3 (one inner segment per
// edge) along v = 0 walks outer, outer, then the middle quad split from the
// inner row's second point back to the outer row's third, then outer, outer:
// (1/3, 1/3) takes the outer points 0, 1, 2 (fifths) and (2/3, 1/3) the
// points 2 to 5.
TEST(Tessellator, TheBorderJoinsTheFirstRingInTheReferenceOrder) {
    TessParams p = params(TessDomain::Quads, TessSpacing::Equal, 3.0f);
    p.outer[1] = 5.0f;
    TessOutput o = tessellate(p);
    for (int k = 0; k <= 2; ++k) EXPECT_TRUE(has_edge(o, float(k) / 5, 0, 1 / 3.0f, 1 / 3.0f)) << k;
    for (int k = 2; k <= 5; ++k) EXPECT_TRUE(has_edge(o, float(k) / 5, 0, 2 / 3.0f, 1 / 3.0f)) << k;
    EXPECT_FALSE(has_edge(o, 3 / 5.0f, 0, 1 / 3.0f, 1 / 3.0f));
}

// Adjacent patches with equal outer levels on their shared edge produce
// identical vertices on it (bit for bit), whatever their other levels, and
// an edge's vertices read the same in either direction.
TEST(Tessellator, SharedEdgesMatchBitForBit) {
    for (TessSpacing s : kSpacings)
        for (float l : {1.0f, 2.0f, 3.0f, 4.5f, 7.9f, 64.0f, 13.37f}) {
            auto edge_v = [&](const TessOutput& o, float u_fixed) {
                std::vector<float> v;
                for (const auto& c : o.coords)
                    if (c.u == u_fixed) v.push_back(c.v);
                std::sort(v.begin(), v.end());
                return v;
            };
            TessParams a = params(TessDomain::Quads, s, 3), b = params(TessDomain::Quads, s, 9.25f);
            a.outer[2] = l;  // a's right edge (u = 1) meets b's left edge (u = 0)
            b.outer[0] = l;
            b.inner[0] = 2.5f;
            const auto ra = edge_v(tessellate(a), 1.0f), lb = edge_v(tessellate(b), 0.0f);
            EXPECT_EQ(ra, lb) << "quads, level " << l;
            std::vector<float> mirrored;
            for (float v : ra) mirrored.push_back(1.0f - v);
            std::sort(mirrored.begin(), mirrored.end());
            EXPECT_EQ(ra, mirrored) << "the same points walked the other way";
            // Triangles: the u = 0 edge at level l, with any other levels.
            TessParams t1 = params(TessDomain::Triangles, s, 2),
                       t2 = params(TessDomain::Triangles, s, 11);
            t1.outer[0] = t2.outer[0] = l;
            t2.outer[1] = 3.5f;
            auto tv = [&](const TessOutput& o) {
                std::vector<std::pair<float, float>> v;
                for (const auto& c : o.coords)
                    if (c.u == 0.0f) v.push_back({c.v, c.w});
                std::sort(v.begin(), v.end());
                return v;
            };
            EXPECT_EQ(tv(tessellate(t1)), tv(tessellate(t2))) << "triangles, level " << l;
        }
}

TEST(Tessellator, WindingAndPointMode) {
    for (TessDomain d : {TessDomain::Triangles, TessDomain::Quads}) {
        TessParams p = params(d, TessSpacing::FractionalEven, 5.5f);
        const TessOutput ccw = tessellate(p);
        p.cw = true;
        const TessOutput cw = tessellate(p);
        ASSERT_EQ(ccw.primitives(), cw.primitives());
        for (size_t t = 0; t < ccw.primitives(); ++t) {
            EXPECT_GT(signed_area(ccw, t), 0.0) << "ccw: positive area with a lower-left origin";
            EXPECT_LT(signed_area(cw, t), 0.0);
        }
        // "The primitive generator will generate one point for each distinct
        // vertex produced by tessellation."
        p.point_mode = true;
        const TessOutput pts = tessellate(p);
        EXPECT_EQ(pts.prim, TessOutput::Prim::Points);
        EXPECT_EQ(pts.primitives(), ccw.coords.size());
        EXPECT_EQ(point_set(pts, false), point_set(ccw, false));
        EXPECT_EQ(point_set(pts, false).size(), pts.coords.size()) << "each distinct vertex once";
    }
    // Isolines: "no line is drawn between (0,1) and (1,1)"; lines at v = 0, 1/n, ...
    TessParams p = params(TessDomain::Isolines, TessSpacing::Equal, 1);
    p.outer[0] = 4;
    p.outer[1] = 3;
    const TessOutput iso = tessellate(p);
    EXPECT_EQ(iso.prim, TessOutput::Prim::Lines);
    EXPECT_EQ(iso.primitives(), 12u);
    std::set<float> vs;
    for (const auto& c : iso.coords) vs.insert(c.v);
    EXPECT_EQ(vs, (std::set<float>{0.0f, 0.25f, 0.5f, 0.75f}));
    p.spacing = TessSpacing::FractionalOdd;
    p.outer[0] = 2.5f;  // the number of lines ignores the spacing: ceil(2.5) = 3
    EXPECT_EQ(tessellate(p).primitives(), 9u);
}

// "A patch is discarded by the tessellator if any relevant outer tessellation
// level is less than or equal to zero... [or] NaN... Negative inner levels
// will not cause a patch to be discarded."
TEST(Tessellator, DiscardsPatchesWithAnOuterLevelOfZeroOrNaN) {
    const float nan = std::numeric_limits<float>::quiet_NaN();
    for (TessDomain d : {TessDomain::Triangles, TessDomain::Quads, TessDomain::Isolines}) {
        const int relevant = d == TessDomain::Quads ? 4 : d == TessDomain::Triangles ? 3 : 2;
        for (int e = 0; e < 4; ++e)
            for (float bad : {0.0f, -1.0f, nan}) {
                TessParams p = params(d, TessSpacing::Equal, 4);
                p.outer[e] = bad;
                const TessOutput o = tessellate(p);
                EXPECT_EQ(o.discarded, e < relevant)
                    << "domain " << int(d) << " outer " << e << " = " << bad;
                if (o.discarded) {
                    EXPECT_TRUE(o.coords.empty());
                    EXPECT_EQ(o.primitives(), 0u);
                }
            }
        TessParams p = params(d, TessSpacing::Equal, 4);
        p.inner[0] = p.inner[1] = -5;
        EXPECT_FALSE(tessellate(p).discarded);
    }
}

}  // namespace
}  // namespace gpusim::func
