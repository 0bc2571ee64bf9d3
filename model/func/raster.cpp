#include "func/raster.hpp"

#include <algorithm>
#include <cmath>

#include "gcs/packets.hpp"

namespace gpusim::func {

namespace {
constexpr int32_t kTile = 8;
}

void Rasterizer::triangle(const std::array<WindowVertex, 3>& v, bool front, uint32_t provoking,
                          std::vector<RasterPrim>& prims, std::vector<Quad>& quads) {
    RasterPrim base;
    base.front = front;
    base.provoking = provoking;
    raster(v, base, prims, quads);
}

void Rasterizer::line(const WindowVertex& a, const WindowVertex& b, float width, uint32_t provoking,
                      std::vector<RasterPrim>& prims, std::vector<Quad>& quads) {
    const float dx = b.x - a.x, dy = b.y - a.y;
    if (dx == 0 && dy == 0) return;
    const float h = std::max(width, 1.0f) * 0.5f;
    // x-major lines widen vertically, y-major ones horizontally (§14.5.2).
    const float ox = std::fabs(dx) >= std::fabs(dy) ? 0.0f : h,
                oy = std::fabs(dx) >= std::fabs(dy) ? h : 0.0f;
    auto moved = [](WindowVertex v, float x, float y) {
        v.x += x;
        v.y += y;
        return v;
    };
    const WindowVertex a0 = moved(a, -ox, -oy), a1 = moved(a, ox, oy), b0 = moved(b, -ox, -oy),
                       b1 = moved(b, ox, oy);
    RasterPrim base;
    base.front = true;
    base.provoking = provoking;
    raster({a0, b0, b1}, base, prims, quads);
    raster({a0, b1, a1}, base, prims, quads);
}

void Rasterizer::point(const WindowVertex& v, float size, std::vector<RasterPrim>& prims,
                       std::vector<Quad>& quads, uint32_t provoking) {
    const float h = std::max(size, 1.0f) * 0.5f;
    auto at = [&](float x, float y) {
        WindowVertex w = v;
        w.x += x;
        w.y += y;
        return w;
    };
    RasterPrim base;
    base.front = true;
    base.provoking = provoking == UINT32_MAX ? v.id : provoking;
    base.is_point = true;
    base.px = v.x;
    base.py = v.y;
    base.psize = std::max(size, 1.0f);
    if (legacy_points_ && samples_ == 1 && std::isfinite(v.x) && std::isfinite(v.y)) {
        // GL 2.1 §3.4.1: the width rounded to an integer w; the fragments are
        // the w x w pixels around (floor(x) + 1/2) for odd w, around
        // floor(x + 1/2) for even w, as llvmpipe's lp_setup_point counts
        // them (in its y-down rows for a window-system framebuffer).
        const int64_t w = std::max<int64_t>(1, std::llround(size));
        auto first = [&](float c) {
            const auto f = int64_t(std::floor(double(c) + (w % 2 ? 0.0 : 0.5)));
            return f - (w % 2 ? (w - 1) / 2 : w / 2);
        };
        const int64_t x0 = first(v.x);
        const double y_setup = flip_height_ ? double(flip_height_) - double(v.y) : double(v.y);
        int64_t y0 = first(float(y_setup));
        if (flip_height_) y0 = flip_height_ - (y0 + w);  // back to y-up rows
        // The square's sides on pixel edges: every centre is strictly inside or outside.
        const float l = float(x0), r = float(x0 + w), b = float(y0), t = float(y0 + w);
        auto corner = [&](float x, float y) {
            WindowVertex c = v;
            c.x = x;
            c.y = y;
            return c;
        };
        raster({corner(l, b), corner(r, b), corner(r, t)}, base, prims, quads);
        raster({corner(l, b), corner(r, t), corner(l, t)}, base, prims, quads);
        return;
    }
    raster({at(-h, -h), at(h, -h), at(h, h)}, base, prims, quads);
    raster({at(-h, -h), at(h, h), at(-h, h)}, base, prims, quads);
}

PlaneSetup Rasterizer::plane_setup(const std::array<WindowVertex, 3>& v, bool clockwise) const {
    // llvmpipe's triangle_both: a triangle clockwise in its (y-down) space is
    // set up as (v1, v0, v2), or (v0, v2, v1) when the first vertex provokes.
    std::array<size_t, 3> o{0, 1, 2};
    if (clockwise)
        o = provoking_first_ ? std::array<size_t, 3>{0, 2, 1} : std::array<size_t, 3>{1, 0, 2};
    PlaneSetup s;
    float x[3], y[3];
    for (size_t i = 0; i < 3; ++i) {
        const WindowVertex& w = v[o[i]];
        s.id[i] = w.id;
        s.inv_w[i] = w.inv_w;
        x[i] = w.x;
        y[i] = flip_height_ ? float(flip_height_) - w.y : w.y;
    }
    // lp_state_setup.c's init_args, operation for operation in single precision.
    s.x0c = x[0] - 0.5f;
    s.y0c = y[0] - 0.5f;
    const float dx01 = x[0] - x[1], dy01 = y[0] - y[1];
    const float dx20 = x[2] - x[0], dy20 = y[2] - y[0];
    const float e = dx01 * dy20, f = dy01 * dx20;
    // A sliver whose area the snapped edge functions see but single precision
    // does not: its inputs take vertex 0's values rather than infinities.
    float ooa = 1.0f / (e - f);
    if (!std::isfinite(ooa)) ooa = 0.0f;
    s.dx01 = dx01 * ooa;
    s.dy01 = dy01 * ooa;
    s.dx20 = dx20 * ooa;
    s.dy20 = dy20 * ooa;
    return s;
}

void Rasterizer::raster(std::array<WindowVertex, 3> v, const RasterPrim& base,
                        std::vector<RasterPrim>& prims, std::vector<Quad>& quads) {
    const int64_t one = int64_t(1) << bits_;
    const double scale = static_cast<double>(one);
    int64_t X[3], Y[3];
    for (int i = 0; i < 3; ++i) {
        if (!std::isfinite(v[size_t(i)].x) || !std::isfinite(v[size_t(i)].y)) return;
        // Window coordinates beyond +-2^30 subpixels cannot be in bounds
        // (the clipper's guard band keeps real geometry far inside that).
        const double x = std::clamp(double(v[size_t(i)].x) * scale, -1e12, 1e12);
        const double y = std::clamp(double(v[size_t(i)].y) * scale, -1e12, 1e12);
        X[i] = std::llround(x);
        Y[i] = std::llround(y);
    }
    int64_t area = (X[1] - X[0]) * (Y[2] - Y[0]) - (X[2] - X[0]) * (Y[1] - Y[0]);
    if (area == 0) return;
    const PlaneSetup setup = plane_setup(v, flip_height_ ? area < 0 : area > 0);
    if (area < 0) {
        std::swap(v[1], v[2]);
        std::swap(X[1], X[2]);
        std::swap(Y[1], Y[2]);
        area = -area;
    }
    ++stats_.triangles;

    // Edge i is opposite vertex i: E_i(P) = dx (Py - Ya) - dy (Px - Xa),
    // positive inside a counter-clockwise triangle.
    int64_t ex[3], ey[3], e0[3], bias[3], margin[3];
    const int64_t half = one / 2;
    // Each sample's offset from the pixel centre, as a change of every edge.
    const uint32_t samples = samples_;
    int64_t sdelta[gcs::kMaxSamples][3] = {};
    for (int i = 0; i < 3; ++i) {
        const int a = (i + 1) % 3, b = (i + 2) % 3;
        const int64_t dx = X[b] - X[a], dy = Y[b] - Y[a];
        margin[i] = samples > 1 ? (std::abs(dx) + std::abs(dy)) * half : 0;
        for (uint32_t s = 0; s < samples && samples > 1; ++s) {
            const auto pos = gcs::sample_position(samples, s);
            const int64_t ox = (int64_t(pos[0]) << bits_) / 16 - half,
                          oy = (int64_t(pos[1]) << bits_) / 16 - half;
            sdelta[s][i] = dx * oy - dy * ox;
        }
        ex[i] = -dy * one;  // per pixel step in x
        ey[i] = dx * one;   // per pixel step in y
        // Value at the centre of pixel (0, 0).
        e0[i] = dx * (half - Y[a]) - dy * (half - X[a]);
        // Top-left rule in y-up window coordinates: a left edge runs
        // downward, a top edge is horizontal and runs to the left (a bottom
        // edge, for the bottom-left rule, to the right).
        const bool owns = dy < 0 || (dy == 0 && (bottom_left_ ? dx > 0 : dx < 0));
        bias[i] = owns ? 0 : -1;
    }
    auto edge = [&](int i, int32_t px, int32_t py) { return e0[i] + ex[i] * px + ey[i] * py; };

    const int64_t minx = std::min({X[0], X[1], X[2]}), maxx = std::max({X[0], X[1], X[2]});
    const int64_t miny = std::min({Y[0], Y[1], Y[2]}), maxy = std::max({Y[0], Y[1], Y[2]});
    int64_t bx0 = std::max<int64_t>(bounds_.x0, (minx >> bits_) - 1);
    int64_t bx1 = std::min<int64_t>(bounds_.x1, (maxx >> bits_) + 2);
    int64_t by0 = std::max<int64_t>(bounds_.y0, (miny >> bits_) - 1);
    int64_t by1 = std::min<int64_t>(bounds_.y1, (maxy >> bits_) + 2);
    if (bx0 >= bx1 || by0 >= by1) return;

    RasterPrim prim = base;
    prim.setup = setup;
    const double inv_area = 1.0 / static_cast<double>(area);
    // z plane slopes: dz/dx = sum z_i * dlambda_i/dx.
    double dzdx = 0, dzdy = 0;
    for (int i = 0; i < 3; ++i) {
        dzdx += double(v[size_t(i)].z) * double(ex[i]) * inv_area;
        dzdy += double(v[size_t(i)].z) * double(ey[i]) * inv_area;
    }
    prim.dzdx = static_cast<float>(dzdx);
    prim.dzdy = static_cast<float>(dzdy);
    const auto prim_index = static_cast<uint32_t>(prims.size());
    prims.push_back(prim);
    const float z0 = v[0].z, z1 = v[1].z, z2 = v[2].z;

    const int32_t tx0 = static_cast<int32_t>(bx0) & ~(kTile - 1),
                  ty0 = static_cast<int32_t>(by0) & ~(kTile - 1);
    for (int32_t ty = ty0; ty < by1; ty += kTile) {
        for (int32_t tx = tx0; tx < bx1; tx += kTile) {
            // Reject the tile when any edge excludes all four corner pixels.
            bool outside = false;
            for (int i = 0; i < 3 && !outside; ++i) {
                const int64_t c00 = edge(i, tx, ty), c10 = edge(i, tx + kTile - 1, ty);
                const int64_t c01 = edge(i, tx, ty + kTile - 1),
                              c11 = edge(i, tx + kTile - 1, ty + kTile - 1);
                outside = std::max({c00, c10, c01, c11}) + margin[i] + bias[i] < 0;
            }
            if (outside) continue;
            ++stats_.tiles;
            for (int32_t qy = std::max<int32_t>(ty, static_cast<int32_t>(by0) & ~1);
                 qy < ty + kTile && qy < by1; qy += 2) {
                for (int32_t qx = std::max<int32_t>(tx, static_cast<int32_t>(bx0) & ~1);
                     qx < tx + kTile && qx < bx1; qx += 2) {
                    Quad q;
                    q.x = qx;
                    q.y = qy;
                    q.cover = 0;
                    q.prim = prim_index;
                    for (int p = 0; p < 4; ++p) {
                        const int32_t px = qx + (p & 1), py = qy + (p >> 1);
                        const int64_t w0 = edge(0, px, py), w1 = edge(1, px, py),
                                      w2 = edge(2, px, py);
                        const bool in_bounds = px >= bounds_.x0 && px < bounds_.x1 &&
                                               py >= bounds_.y0 && py < bounds_.y1;
                        q.smask[p] = 0;
                        if (in_bounds && samples == 1) {
                            if (w0 + bias[0] >= 0 && w1 + bias[1] >= 0 && w2 + bias[2] >= 0)
                                q.smask[p] = 1;
                        } else if (in_bounds) {
                            for (uint32_t s = 0; s < samples; ++s)
                                if (w0 + sdelta[s][0] + bias[0] >= 0 &&
                                    w1 + sdelta[s][1] + bias[1] >= 0 &&
                                    w2 + sdelta[s][2] + bias[2] >= 0)
                                    q.smask[p] |= uint8_t(1u << s);
                        }
                        if (q.smask[p]) q.cover |= uint8_t(1u << p);
                        const float l1 = static_cast<float>(double(w1) * inv_area);
                        const float l2 = static_cast<float>(double(w2) * inv_area);
                        // §14.6.1's a z_a + b z_b + c z_c, written as a plane
                        // through z0 (as hardware and llvmpipe evaluate it) so
                        // that a triangle of one depth has exactly that depth
                        // everywhere: rounding noise would otherwise turn
                        // depth ties between coplanar surfaces into speckle.
                        q.z[p] = z0 + l1 * (z1 - z0) + l2 * (z2 - z0);
                    }
                    if (!q.cover) continue;
                    ++stats_.quads;
                    stats_.pixels += static_cast<uint64_t>(__builtin_popcount(q.cover));
                    for (int p = 0; p < 4; ++p)
                        stats_.samples += static_cast<uint64_t>(__builtin_popcount(q.smask[p]));
                    quads.push_back(q);
                }
            }
        }
    }
}

}  // namespace gpusim::func
