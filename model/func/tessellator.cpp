#include "func/tessellator.hpp"

#include <algorithm>
#include <array>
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
    // The stitches of Mesa's tessellator (the Direct3D 11 reference design),
    // which llvmpipe draws: where the specification leaves the triangulation
    // to the implementation (section 11.2.2: "the region between the inner and
    // outer rectangles is filled with triangles ... in an
    // implementation-dependent manner"), the diagonals below decide which
    // heights a displaced surface shows between the domain points.
    //
    // Each joins a row of the outside ring's edge (`o`) to the inside
    // ring's edge (`in`), walked in the same direction.
    //
    // transition(): the outer border to the first inner ring, whose rows
    // have unrelated counts (`o_segs` and `in_segs`: the levels' segment
    // counts; the inner row has in_segs - 2). Each half of the edge is walked
    // from its end to the middle in the order in which a growing level adds
    // points (rank_position()), advancing the inner row for each of its
    // points met and the outer row for each of its own; the middle takes a
    // quad or one triangle by the two counts' parities.
    void transition(const std::vector<uint32_t>& o, int o_segs, const std::vector<uint32_t>& in,
                    int in_segs, bool cw) {
        const int ho = o_segs / 2, hi = in_segs / 2;
        const bool oodd = o_segs % 2, iodd = in_segs % 2;
        size_t a = 0, c = 0;  // current point of the outer and the inner row
        auto outer = [&] {
            tri(o[a], o[a + 1], in[c], cw);
            ++a;
        };
        auto inner = [&] {
            tri(in[c], o[a], in[c + 1], cw);
            ++c;
        };
        if (ho > 0) outer();
        for (int rank = 1; rank <= kRanks; ++rank) {
            const int pos = rank_position(rank, kRanks / 2);
            if (pos < hi) inner();
            if (pos < ho) outer();
        }
        if (oodd && iodd) {
            tri(in[c], o[a], in[c + 1], cw);
            tri(in[c + 1], o[a], o[a + 1], cw);
            ++a, ++c;
        } else if (oodd) {
            outer();
        } else if (iodd) {
            inner();
        }
        for (int rank = kRanks; rank >= 1; --rank) {
            const int pos = rank_position(rank, kRanks / 2);
            if (pos < ho) outer();
            if (pos < hi) inner();
        }
        if (ho > 0) outer();
    }
    // The half-edge position (0 .. 31; 32: the middle, never reached) of the
    // point that a growing level adds `rank`-th (1 .. 32), for half edges of
    // up to 32 points: the ruler order of the reference design's split
    // points, where the even ranks fill the upper half of the positions and
    // the odd ones recurse into the lower.
    static constexpr int kRanks = 32;
    static int rank_position(int rank, int half) {
        if (rank % 2 == 0) return half - 1 + rank / 2;
        if (half == 1) return kRanks;
        return rank_position((rank - 1) / 2 + 1, half / 2);
    }
    // trapezoid(): ring r - 1 to ring r inside the first, the outer row two
    // points longer: a triangle at each end, quads between whose diagonals
    // mirror about the middle (outer-to-inner forward in the first half).
    void trapezoid(const std::vector<uint32_t>& o, const std::vector<uint32_t>& in, bool cw) {
        tri(o[0], o[1], in[0], cw);
        const size_t ni = in.size();
        for (size_t q = 0; q + 1 < ni; ++q) {
            if (q < ni / 2) {
                tri(o[q + 1], in[q + 1], in[q], cw);
                tri(o[q + 1], o[q + 2], in[q + 1], cw);
            } else {
                tri(in[q], o[q + 1], o[q + 2], cw);
                tri(in[q], o[q + 2], in[q + 1], cw);
            }
        }
        tri(o[ni], o[ni + 1], in[ni - 1], cw);
    }
    // strip(): the quads between two rows of equal length, each split from
    // the second row's point to the first row's next; with `except_middle`
    // the middle quad the other way.
    void strip(const std::vector<uint32_t>& o, const std::vector<uint32_t>& in, bool except_middle,
               bool cw) {
        const size_t ni = in.size();
        for (size_t q = 0; q + 1 < ni; ++q) {
            if (except_middle && q + 1 == ni / 2) {
                tri(o[q], in[q + 1], in[q], cw);
                tri(o[q], o[q + 1], in[q + 1], cw);
            } else {
                tri(in[q], o[q], o[q + 1], cw);
                tri(in[q], o[q + 1], in[q + 1], cw);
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
    // A ring: per edge, its vertices from corner to corner. Edges: 0 is u = 0 (from (0,1,0) to
    // (0,0,1)), 1 is v = 0 (from (0,0,1) to (1,0,0)), 2 is w = 0 (from (1,0,0)
    // to (0,1,0)), the outer levels' order.
    struct Ring {
        std::vector<uint32_t> v[3];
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
    }
    const std::vector<float>& t = in.points;
    Ring prev = std::move(ring0);
    int k = 1;
    // The border to the first inner ring by a transition, each ring to the
    // next by a trapezoid, as in the quad domain.
    auto join = [&](int e, const std::vector<uint32_t>& o, const std::vector<uint32_t>& i) {
        if (k == 1)
            b.transition(o, outer[e].segments, i, n, cw);
        else
            b.trapezoid(o, i, cw);
    };
    for (;; ++k) {
        const int segs = n - 2 * k;
        Ring cur;
        if (segs <= 0) {
            // Degenerate: the centre point, joined to every vertex of the ring around it.
            const uint32_t c = b.add(1.0f / 3.0f, 1.0f / 3.0f, 1.0f / 3.0f);
            for (int e = 0; e < 3; ++e) join(e, prev.v[e], {c});
            return;
        }
        const float s = t[size_t(k)];
        float cc[3][3];
        for (int c = 0; c < 3; ++c) corner(c, s, cc[c]);
        uint32_t ci[3];
        for (int c = 0; c < 3; ++c) ci[c] = b.add(cc[c][0], cc[c][1], cc[c][2]);
        for (int e = 0; e < 3; ++e) {
            cur.v[e].push_back(ci[from[e]]);
            for (int i = k + 1; i < n - k; ++i) {
                // The perpendicular through the outer edge's vertex t_i meets
                // the inner edge at its affine position (t_i - s) / (1 - 2s).
                const float x = (t[size_t(i)] - s) / (1.0f - 2.0f * s);
                const float* A = cc[from[e]];
                const float* Z = cc[to[e]];
                cur.v[e].push_back(b.add(A[0] + (Z[0] - A[0]) * x, A[1] + (Z[1] - A[1]) * x,
                                         A[2] + (Z[2] - A[2]) * x));
            }
            cur.v[e].push_back(ci[to[e]]);
        }
        for (int e = 0; e < 3; ++e) join(e, prev.v[e], cur.v[e]);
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
        // Every level one: the quad as two triangles split along (1,0)-(0,1).
        const uint32_t a = b.add(0, 0, 0), c = b.add(1, 0, 0), d = b.add(1, 1, 0),
                       e = b.add(0, 1, 0);
        b.tri(a, c, e, cw);
        b.tri(c, d, e, cw);
        return;
    }
    // Either inner level at one (with anything above one) counts as 1 + epsilon.
    if (iu.segments == 1) iu = subdivide(std::nextafter(1.0f, 2.0f), p.spacing, p.max_level);
    if (iv.segments == 1) iv = subdivide(std::nextafter(1.0f, 2.0f), p.spacing, p.max_level);
    const int m = iu.segments, n = iv.segments;
    const auto &tu = iu.points, &tv = iv.points;
    // The inner grid's vertices (columns 1 .. m-1, rows 1 .. n-1), made on first use.
    std::vector<uint32_t> grid(size_t(m + 1) * size_t(n + 1), ~0u);
    auto at = [&](int i, int j) {
        uint32_t& id = grid[size_t(j) * size_t(m + 1) + size_t(i)];
        if (id == ~0u) id = b.add(tu[size_t(i)], tv[size_t(j)], 0);
        return id;
    };
    // Concentric rings, each walked as four edges that share their corners:
    // edge 0 is u = lo from v = hi down to v = lo, edge 1 is v = lo from
    // u = lo to hi, edge 2 is u = hi from v = lo to hi, edge 3 is v = hi
    // from u = hi down to lo (the outer levels' order: u = 0, v = 0, u = 1,
    // v = 1). Ring 0 is the patch's border, subdivided by the outer levels;
    // ring r > 0 is the rectangle of the inner grid between points r and
    // m - r along u, r and n - r along v (a row or a point where it closes).
    using Ring = std::array<std::vector<uint32_t>, 4>;
    const uint32_t c00 = b.add(0, 0, 0), c10 = b.add(1, 0, 0), c11 = b.add(1, 1, 0),
                   c01 = b.add(0, 1, 0);
    Ring ring0;
    {
        auto edge = [&](int e, uint32_t first, uint32_t last, bool along_v, float fixed,
                        bool down) {
            std::vector<uint32_t> v = {first};
            const auto& q = outer[e].points;
            const size_t k = q.size();
            for (size_t i = 1; i + 1 < k; ++i) {
                const float x = q[down ? k - 1 - i : i];
                v.push_back(along_v ? b.add(fixed, x, 0) : b.add(x, fixed, 0));
            }
            v.push_back(last);
            return v;
        };
        ring0[0] = edge(0, c01, c00, true, 0, true);
        ring0[1] = edge(1, c00, c10, false, 0, false);
        ring0[2] = edge(2, c10, c11, true, 1, false);
        ring0[3] = edge(3, c11, c01, false, 1, true);
    }
    auto ring = [&](int r) {
        Ring g;
        for (int j = n - r; j >= r; --j) g[0].push_back(at(r, j));
        for (int i = r; i <= m - r; ++i) g[1].push_back(at(i, r));
        for (int j = r; j <= n - r; ++j) g[2].push_back(at(m - r, j));
        for (int i = m - r; i >= r; --i) g[3].push_back(at(i, n - r));
        return g;
    };
    // Rings to the centre: (points + 1) / 2 along the shorter axis, counting
    // the centre row of an even level.
    const int rings = std::min((m + 2) / 2, (n + 2) / 2);
    Ring outside = std::move(ring0);
    for (int r = 1; r < rings; ++r) {
        Ring inside = ring(r);
        for (int e = 0; e < 4; ++e) {
            if (r == 1)
                b.transition(outside[size_t(e)], outer[e].segments, inside[size_t(e)],
                             e % 2 ? m : n, cw);
            else
                b.trapezoid(outside[size_t(e)], inside[size_t(e)], cw);
        }
        outside = std::move(inside);
    }
    // An odd level on the shorter axis leaves a strip of quads one segment
    // wide in the middle, between the innermost ring's two long edges.
    const int c = rings - 1;
    if (m > n && n % 2) {
        std::vector<uint32_t> bottom, top;
        for (int i = c; i <= m - c; ++i) bottom.push_back(at(i, c)), top.push_back(at(i, c + 1));
        b.strip(bottom, top, false, cw);
    } else if (n >= m && m % 2) {
        std::vector<uint32_t> left, right;
        for (int j = n - c; j >= c; --j) left.push_back(at(c, j)), right.push_back(at(c + 1, j));
        b.strip(left, right, n % 2 == 1, cw);
    }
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
