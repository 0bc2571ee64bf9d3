#include "func/tessellator.hpp"

#include <algorithm>
#include <bit>
#include <cmath>

namespace gpusim::func {

EdgeSubdivision subdivide(float level, TessSpacing spacing, int max_level) {
    EdgeSubdivision e;
    // Section 11.2.2: equal spacing clamps to [1, max] and rounds up to an
    // integer; fractional even clamps to [2, max] and rounds up to an even
    // integer; fractional odd clamps to [1, max - 1] and rounds up to an odd
    // integer. (A NaN inner level takes the lower bound.)
    const float maxf = float(max_level);
    float lo = 1, hi = maxf;
    if (spacing == TessSpacing::FractionalEven) lo = 2;
    if (spacing == TessSpacing::FractionalOdd) hi = maxf - 1;
    const float f = std::isnan(level) ? lo : std::clamp(level, lo, hi);
    int n = int(std::ceil(f));
    if (spacing == TessSpacing::FractionalEven && n % 2) ++n;
    if (spacing == TessSpacing::FractionalOdd && n % 2 == 0) ++n;
    e.clamped = f;
    e.segments = n;
    e.points.assign(size_t(n) + 1, 0.0f);
    if (spacing == TessSpacing::Equal || n == 1) {
        // The upper half directly, the lower half as 1 - its mirror, which is
        // exact (Sterbenz) for positions >= 0.5: the set is exactly symmetric.
        for (int i = n; 2 * i >= n; --i) {
            const float p = i == n ? 1.0f : 2 * i == n ? 0.5f : float(i) / float(n);
            e.points[size_t(i)] = p;
            e.points[size_t(n - i)] = 1.0f - p;
        }
        e.points[0] = 0.0f;
        return e;
    }
    // Fractional spacing. The specification asks for n - 2 equal segments and
    // two shorter ones placed symmetrically, shrinking as f falls to n - 2.
    // Where they go is the implementation's choice; we place the points as
    // Mesa's tessellator (the Direct3D 11 reference design) does, so frames
    // agree with llvmpipe's. Each point of the half edge moves linearly, with
    // the fraction of f / 2 above its floor, from its place in the uniform
    // subdivision at the floor's segment count to its place at the ceiling's;
    // the one point the ceiling adds (the split point) is chosen by clearing
    // the floor's most significant bit, so that as f grows new points appear
    // spread over the edge rather than all in one place. Positions are
    // computed in 16.16 fixed point, as there: the two halves mirror exactly.
    const bool odd = spacing == TessSpacing::FractionalOdd;
    constexpr int64_t kOne = 1 << 16;
    int64_t ff = std::llround(double(f) * double(kOne));
    // A level just above a whole number (the inner level's 1 + epsilon)
    // stays above it in fixed point, so that it has the n segments above.
    if (ff <= (int64_t(n) - (odd ? 2 : 2)) * kOne) ff = (int64_t(n) - 2) * kOne + 1;
    int64_t half = (ff + 1) / 2;
    if (odd) half += kOne / 2;
    const int64_t floor_half = half & ~(kOne - 1), ceil_half = (half + kOne - 1) & ~(kOne - 1);
    const int64_t fraction = half - floor_half;
    const int half_points = int(ceil_half >> 16);
    auto remove_msb = [](int64_t v) {
        return v == 0 ? 0 : v & ~(int64_t(1) << (63 - std::countl_zero(uint64_t(v))));
    };
    int64_t split;
    if (ceil_half == floor_half)
        split = half_points + 1;
    else if (odd)
        split = floor_half == kOne ? 0 : (remove_msb((floor_half >> 16) - 1) << 1) + 1;
    else
        split = (remove_msb(floor_half >> 16) << 1) + 1;
    const int64_t floor_segments = ((floor_half * 2) >> 16) - (odd ? 1 : 0);
    const int64_t ceil_segments = ((ceil_half * 2) >> 16) - (odd ? 1 : 0);
    auto reciprocal = [&](int64_t s) { return s > 0 ? (kOne + s / 2) / s : 0; };
    const int64_t inv_floor = reciprocal(floor_segments), inv_ceil = reciprocal(ceil_segments);
    for (int i = 0; i <= n; ++i) {
        int point = i;
        bool flip = false;
        if (point >= half_points) {
            point = 2 * half_points - point - (odd ? 1 : 0);
            flip = true;
        }
        int64_t loc;
        if (point == half_points) {
            loc = kOne / 2;
        } else {
            const int64_t on_ceil = point, on_floor = point > split ? point - 1 : point;
            const int64_t a = on_floor * inv_floor, b = on_ceil * inv_ceil;
            loc = ((kOne - fraction) * a + fraction * b + kOne / 2) >> 16;
        }
        if (flip) loc = kOne - loc;
        e.points[size_t(i)] = float(double(loc) / double(kOne));
    }
    e.points[0] = 0.0f;
    return e;
}

namespace {

struct Builder {
    TessOutput out;
    uint32_t add(float u, float v, float w) {
        out.coords.push_back({u, v, w});
        return uint32_t(out.coords.size() - 1);
    }
    void tri(uint32_t a, uint32_t b, uint32_t c, bool cw) {
        const TessCoord &p = out.coords[a], &q = out.coords[b], &r = out.coords[c];
        const double area = double(p.u) * q.v - double(q.u) * p.v + double(q.u) * r.v -
                            double(r.u) * q.v + double(r.u) * p.v - double(p.u) * r.v;
        // Lower-left origin: counter-clockwise when the area is positive.
        if ((area > 0) == cw) std::swap(b, c);
        out.indices.insert(out.indices.end(), {a, b, c});
    }
    // Fills the strip between a subdivided outer edge and the inner edge
    // facing it, joining vertices in order of their position along the edge
    // (`op`, `ip`: positions projected on the outer edge, both increasing).
    void zip(const std::vector<uint32_t>& o, const std::vector<float>& op,
             const std::vector<uint32_t>& in, const std::vector<float>& ip, bool cw) {
        size_t i = 0, j = 0;
        while (i + 1 < o.size() || j + 1 < in.size()) {
            const bool outer = j + 1 == in.size() || (i + 1 < o.size() && op[i + 1] <= ip[j + 1]);
            if (outer) {
                tri(o[i], o[i + 1], in[j], cw);
                ++i;
            } else {
                tri(o[i], in[j + 1], in[j], cw);
                ++j;
            }
        }
    }
};

bool bad_outer(float l) {
    return std::isnan(l) || l <= 0.0f;
}

// An inner level that rounds to one while an outer level does not counts as
// 1 + epsilon (section 11.2.2).
EdgeSubdivision inner_level(float level, TessSpacing s, int max, bool any_outer_above_one) {
    EdgeSubdivision e = subdivide(level, s, max);
    if (e.segments == 1 && any_outer_above_one) e = subdivide(std::nextafter(1.0f, 2.0f), s, max);
    return e;
}

void triangles(const TessParams& p, Builder& b) {
    EdgeSubdivision outer[3];
    bool above = false;
    for (int e = 0; e < 3; ++e) {
        outer[e] = subdivide(p.outer[e], p.spacing, p.max_level);
        above |= outer[e].segments > 1;
    }
    const EdgeSubdivision in = inner_level(p.inner[0], p.spacing, p.max_level, above);
    const int n = in.segments;
    const bool cw = p.cw;
    if (n == 1 && !above) {
        // Every level one: the single triangle (0,0,1), (1,0,0), (0,1,0).
        const uint32_t a = b.add(0, 0, 1), c = b.add(1, 0, 0), d = b.add(0, 1, 0);
        b.tri(a, c, d, cw);
        return;
    }
    // A ring: per edge, its vertices from corner to corner and their positions
    // projected on the outer edge. Edges: 0 is u = 0 (from (0,1,0) to
    // (0,0,1)), 1 is v = 0 (from (0,0,1) to (1,0,0)), 2 is w = 0 (from (1,0,0)
    // to (0,1,0)), the outer levels' order.
    struct Ring {
        std::vector<uint32_t> v[3];
        std::vector<float> pos[3];
    };
    auto corner = [](int c, float s, float out[3]) {
        // The corner of an inner ring whose edges pass through the outer
        // subdivision's vertex at distance s from each corner: on the corner's
        // bisector, 4s/3 of the way to the opposite edge.
        const float near = 1.0f - 4.0f * s / 3.0f, far = 2.0f * s / 3.0f;
        out[0] = out[1] = out[2] = far;
        out[c] = near;
    };
    // Corner index at the start and end of each edge: C1 -> C2, C2 -> C0, C0 -> C1.
    const int from[3] = {1, 2, 0}, to[3] = {2, 0, 1};
    Ring ring0;
    uint32_t corners[3] = {b.add(1, 0, 0), b.add(0, 1, 0), b.add(0, 0, 1)};
    for (int e = 0; e < 3; ++e) {
        const auto& q = outer[e].points;
        ring0.v[e].push_back(corners[from[e]]);
        for (size_t i = 1; i + 1 < q.size(); ++i) {
            // Exact on the edge: the two non-zero weights are 1 - q and q.
            float c[3] = {0, 0, 0};
            c[from[e]] = q[q.size() - 1 - i];
            c[to[e]] = q[i];
            ring0.v[e].push_back(b.add(c[0], c[1], c[2]));
        }
        ring0.v[e].push_back(corners[to[e]]);
        ring0.pos[e] = q;
    }
    const std::vector<float>& t = in.points;
    Ring prev = std::move(ring0);
    for (int k = 1;; ++k) {
        const int segs = n - 2 * k;
        Ring cur;
        if (segs <= 0) {
            // Degenerate: the centre point, joined to every vertex of the ring around it.
            const uint32_t c = b.add(1.0f / 3.0f, 1.0f / 3.0f, 1.0f / 3.0f);
            for (int e = 0; e < 3; ++e) b.zip(prev.v[e], prev.pos[e], {c}, {0.5f}, cw);
            return;
        }
        const float s = t[size_t(k)];
        float cc[3][3];
        for (int c = 0; c < 3; ++c) corner(c, s, cc[c]);
        uint32_t ci[3];
        for (int c = 0; c < 3; ++c) ci[c] = b.add(cc[c][0], cc[c][1], cc[c][2]);
        for (int e = 0; e < 3; ++e) {
            cur.v[e].push_back(ci[from[e]]);
            cur.pos[e].push_back(t[size_t(k)]);
            for (int i = k + 1; i < n - k; ++i) {
                // The perpendicular through the outer edge's vertex t_i meets
                // the inner edge at its affine position (t_i - s) / (1 - 2s).
                const float x = (t[size_t(i)] - s) / (1.0f - 2.0f * s);
                const float* A = cc[from[e]];
                const float* Z = cc[to[e]];
                cur.v[e].push_back(b.add(A[0] + (Z[0] - A[0]) * x, A[1] + (Z[1] - A[1]) * x,
                                         A[2] + (Z[2] - A[2]) * x));
                cur.pos[e].push_back(t[size_t(i)]);
            }
            cur.v[e].push_back(ci[to[e]]);
            cur.pos[e].push_back(t[size_t(n - k)]);
        }
        for (int e = 0; e < 3; ++e) b.zip(prev.v[e], prev.pos[e], cur.v[e], cur.pos[e], cw);
        if (segs == 1) {
            // The innermost triangle, not subdivided, is emitted as it is.
            b.tri(ci[0], ci[1], ci[2], cw);
            return;
        }
        prev = std::move(cur);
    }
}

void quads(const TessParams& p, Builder& b) {
    EdgeSubdivision outer[4];
    bool above = false;
    for (int e = 0; e < 4; ++e) {
        outer[e] = subdivide(p.outer[e], p.spacing, p.max_level);
        above |= outer[e].segments > 1;
    }
    EdgeSubdivision iu = subdivide(p.inner[0], p.spacing, p.max_level),
                    iv = subdivide(p.inner[1], p.spacing, p.max_level);
    const bool cw = p.cw;
    if (iu.segments == 1 && iv.segments == 1 && !above) {
        const uint32_t a = b.add(0, 0, 0), c = b.add(1, 0, 0), d = b.add(1, 1, 0),
                       e = b.add(0, 1, 0);
        b.tri(a, c, d, cw);
        b.tri(a, d, e, cw);
        return;
    }
    // Either inner level at one (with anything above one) counts as 1 + epsilon.
    if (iu.segments == 1) iu = subdivide(std::nextafter(1.0f, 2.0f), p.spacing, p.max_level);
    if (iv.segments == 1) iv = subdivide(std::nextafter(1.0f, 2.0f), p.spacing, p.max_level);
    const int m = iu.segments, n = iv.segments;
    const auto &tu = iu.points, &tv = iv.points;
    // The inner grid's vertices, columns 1 .. m-1 by rows 1 .. n-1.
    std::vector<uint32_t> grid(size_t(m + 1) * size_t(n + 1), 0);
    auto at = [&](int i, int j) -> uint32_t& {
        return grid[size_t(j) * size_t(m + 1) + size_t(i)];
    };
    for (int j = 1; j < n; ++j)
        for (int i = 1; i < m; ++i) at(i, j) = b.add(tu[size_t(i)], tv[size_t(j)], 0);
    for (int j = 1; j + 1 < n; ++j)
        for (int i = 1; i + 1 < m; ++i) {
            b.tri(at(i, j), at(i + 1, j), at(i + 1, j + 1), cw);
            b.tri(at(i, j), at(i + 1, j + 1), at(i, j + 1), cw);
        }
    // The outer edges, each with its own level: u = 0 (along v), v = 0 (along
    // u), u = 1 (along v), v = 1 (along u).
    const uint32_t c00 = b.add(0, 0, 0), c10 = b.add(1, 0, 0), c11 = b.add(1, 1, 0),
                   c01 = b.add(0, 1, 0);
    auto outer_edge = [&](int e, uint32_t first, uint32_t last, bool along_v, float fixed) {
        std::vector<uint32_t> v = {first};
        const auto& q = outer[e].points;
        for (size_t i = 1; i + 1 < q.size(); ++i)
            v.push_back(along_v ? b.add(fixed, q[i], 0) : b.add(q[i], fixed, 0));
        v.push_back(last);
        return v;
    };
    const std::vector<uint32_t> left = outer_edge(0, c00, c01, true, 0),
                                bottom = outer_edge(1, c00, c10, false, 0),
                                right = outer_edge(2, c10, c11, true, 1),
                                top = outer_edge(3, c01, c11, false, 1);
    // The inner rectangle's edges (a single point or line where m or n is 2).
    std::vector<uint32_t> il, ir, ib, it;
    std::vector<float> pl, pb;
    for (int j = 1; j < n; ++j) {
        il.push_back(at(1, j));
        ir.push_back(at(m - 1, j));
        pl.push_back(tv[size_t(j)]);
    }
    for (int i = 1; i < m; ++i) {
        ib.push_back(at(i, 1));
        it.push_back(at(i, n - 1));
        pb.push_back(tu[size_t(i)]);
    }
    b.zip(left, outer[0].points, il, pl, cw);
    b.zip(bottom, outer[1].points, ib, pb, cw);
    b.zip(right, outer[2].points, ir, pl, cw);
    b.zip(top, outer[3].points, it, pb, cw);
}

void isolines(const TessParams& p, Builder& b) {
    // The number of lines from the first outer level, always at equal
    // spacing; the segments of each from the second, at the given spacing.
    const EdgeSubdivision lines = subdivide(p.outer[0], TessSpacing::Equal, p.max_level);
    const EdgeSubdivision segs = subdivide(p.outer[1], p.spacing, p.max_level);
    b.out.prim = TessOutput::Prim::Lines;
    for (int l = 0; l < lines.segments; ++l) {
        const float v = lines.points[size_t(l)];  // 0, 1/n, ..., (n-1)/n: no line at v = 1
        uint32_t prev = b.add(0, v, 0);
        for (size_t i = 1; i < segs.points.size(); ++i) {
            const uint32_t cur = b.add(segs.points[i], v, 0);
            b.out.indices.insert(b.out.indices.end(), {prev, cur});
            prev = cur;
        }
    }
}

}  // namespace

TessOutput tessellate(const TessParams& p) {
    Builder b;
    const int relevant = p.domain == TessDomain::Quads       ? 4
                         : p.domain == TessDomain::Triangles ? 3
                                                             : 2;
    for (int i = 0; i < relevant; ++i)
        if (bad_outer(p.outer[i])) {
            b.out.discarded = true;
            b.out.prim = p.point_mode                       ? TessOutput::Prim::Points
                         : p.domain == TessDomain::Isolines ? TessOutput::Prim::Lines
                                                            : TessOutput::Prim::Triangles;
            return b.out;
        }
    switch (p.domain) {
        case TessDomain::Triangles:
            triangles(p, b);
            break;
        case TessDomain::Quads:
            quads(p, b);
            break;
        case TessDomain::Isolines:
            isolines(p, b);
            break;
    }
    if (p.point_mode) {
        // One point per distinct vertex the tessellation produced.
        b.out.prim = TessOutput::Prim::Points;
        b.out.indices.resize(b.out.coords.size());
        for (uint32_t i = 0; i < b.out.coords.size(); ++i) b.out.indices[i] = i;
    }
    return b.out;
}

}  // namespace gpusim::func
