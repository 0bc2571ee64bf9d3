#include "func/raster.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "gcs/packets.hpp"

namespace gpusim::func {

namespace {
constexpr int32_t kTile = 8;

// llvmpipe's sign(): true for +0 and -0 as for any x >= 0.
bool nonnegative(float x) {
    return x >= 0.0f;
}
}  // namespace

void Rasterizer::triangle(const std::array<WindowVertex, 3>& v, bool front, uint32_t provoking,
                          std::vector<RasterPrim>& prims, std::vector<Quad>& quads) {
    RasterPrim base;
    base.front = front;
    base.provoking = provoking;
    raster(v, base, prims, quads);
}

// GL 4.6 §14.5.1 (GL 2.1 §3.4.1): a non-antialiased line produces the
// fragments whose diamonds it exits, "the region R_f = {(x, y) | |x - x_f| +
// |y - y_f| < 1/2}", so a segment drawn from pixel centre to pixel centre
// covers its start and not its end, whichever way it runs. llvmpipe
// (lp_setup_line.c, as Mesa 22.3 has it) decides that for the two endpoints
// and moves the ends of an axis-aligned parallelogram, round(width) wide
// across the minor axis, by up to half a pixel so that its fill rule gives
// those answers; the sides follow the edge rule of triangles. Its guess of
// what the unmoved end covers looks only at the side of the pixel centre the
// endpoint lies on, so an end exactly on a centre can still be left out: a
// y-major segment leaving a centre downwards in its setup space. That is
// what Mesa draws, so it is what this draws. A multisampled line is the
// rectangle of §14.5.4 instead, width wide and centred on the segment.
// The inputs are planes along the line alone (GL 2.1 §3.4.1's t, "the
// preferred wide-lines formula"), from the unmoved endpoints.
void Rasterizer::line(const WindowVertex& a, const WindowVertex& b, float width, uint32_t provoking,
                      std::vector<RasterPrim>& prims, std::vector<Quad>& quads) {
    if (!std::isfinite(a.x) || !std::isfinite(a.y) || !std::isfinite(b.x) || !std::isfinite(b.y))
        return;
    // llvmpipe's setup space: y down from the top of a window-system framebuffer.
    const float height = float(flip_height_);
    auto setup_y = [&](float y) { return flip_height_ ? height - y : y; };
    const float ax = a.x, ay = setup_space_y(a), bx = b.x, by = setup_space_y(b);
    const float dx = ax - bx, dy = ay - by;
    const float length2 = dx * dx + dy * dy;
    if (length2 == 0) return;

    const float one = float(int64_t(1) << bits_);
    auto snap = [&](float v) { return int64_t(std::nearbyint(one * v)); };
    std::array<int64_t, 4> X{}, Y{};
    float along_x = dx, along_y = dy;  // the direction the inputs' planes vary in
    float offset = 0.5f;               // llvmpipe's pixel_offset (none when multisampled)
    if (samples_ > 1) {
        offset = 0.0f;
        const float scale = (width * 0.5f) / std::sqrt(length2);
        const int64_t tx = snap(-dy * scale), ty = snap(dx * scale);
        X = {snap(ax) - tx, snap(bx) - tx, snap(bx) + tx, snap(ax) + tx};
        Y = {snap(ay) - ty, snap(by) - ty, snap(by) + ty, snap(ay) + ty};
    } else {
        const int64_t half_width =
            int64_t(std::nearbyint(std::max(width, 1.0f))) * int64_t(one) / 2;
        // Each endpoint's offset from its pixel's centre.
        const float a_dx = ax - std::floor(ax) - 0.5f, a_dy = ay - std::floor(ay) - 0.5f;
        float b_dx = bx - std::floor(bx) - 0.5f, b_dy = by - std::floor(by) - 0.5f;
        auto frac = [](float f) { return f - std::floor(f); };
        // (p, q): the unmoved start and end in the order the parallelogram is
        // built; (po, qo) how far each moves along the major axis.
        float p_major, p_minor, q_major, q_minor, po = 0, qo = 0;
        const bool x_major = std::fabs(dx) >= std::fabs(dy);
        // In major/minor terms: d the major delta, e the minor one.
        const float d = x_major ? dx : dy, e = x_major ? dy : dx;
        const float s_major = x_major ? a_dx : a_dy, s_minor = x_major ? a_dy : a_dx;
        float e_major = x_major ? b_dx : b_dy, e_minor = x_major ? b_dy : b_dx;
        if (e_minor == -0.5f && e < 0.0f) e_minor = 0.5f;
        if (x_major)
            b_dy = e_minor;
        else
            b_dx = e_minor;
        const float slope = e / d;
        const float a_minor_pos = x_major ? ay : ax, b_minor_pos = x_major ? by : bx;
        bool draw_start, draw_end;
        if (std::fabs(a_dx) + std::fabs(a_dy) < 0.5f) {
            draw_start = true;  // inside the start's diamond: the segment leaves it
        } else if (x_major ? nonnegative(s_major) == nonnegative(-d)
                           : nonnegative(-s_major) == nonnegative(d)) {
            draw_start = false;  // it starts past the centre, heading away
        } else if (x_major ? nonnegative(-s_minor) != nonnegative(e)
                           : nonnegative(s_minor) != nonnegative(-e)) {
            draw_start = true;
        } else {
            const float cross = frac(a_minor_pos) + s_major * slope;
            draw_start = cross < 1.0f && cross > 0.0f;
        }
        if (std::fabs(b_dx) + std::fabs(b_dy) < 0.5f) {
            draw_end = false;  // it ends inside the last diamond
        } else if (x_major ? nonnegative(e_major) != nonnegative(-d)
                           : nonnegative(-e_major) != nonnegative(d)) {
            draw_end = false;
        } else if (x_major ? nonnegative(-e_minor) == nonnegative(e)
                           : nonnegative(e_minor) == nonnegative(-e)) {
            draw_end = true;
        } else {
            const float cross = frac(b_minor_pos) + e_major * slope;
            draw_end = cross < 1.0f && (x_major ? cross > 0.0f : cross >= 0.0f);
        }
        // What the unmoved parallelogram would cover, by llvmpipe's guess.
        const bool will_start = x_major ? nonnegative(-s_major) != nonnegative(d)
                                        : nonnegative(s_major) == nonnegative(d);
        const bool will_end = (x_major ? nonnegative(e_major) == nonnegative(-d)
                                       : nonnegative(-e_major) == nonnegative(d)) ||
                              e_major == 0;
        // The parallelogram runs from the end with the greater major
        // coordinate (x-major) or the lesser one (y-major, in setup space).
        const bool swap = x_major ? d < 0 : d > 0;
        const float toward = x_major ? (swap ? -0.5f : 0.5f) : (swap ? 0.5f : -0.5f);
        if (will_start != draw_start) (swap ? qo : po) = -s_major + toward;
        if (will_end != draw_end) (swap ? po : qo) = -e_major + toward;
        const float a_major_pos = x_major ? ax : ay, b_major_pos = x_major ? bx : by;
        p_major = swap ? b_major_pos : a_major_pos;
        p_minor = swap ? b_minor_pos : a_minor_pos;
        q_major = swap ? a_major_pos : b_major_pos;
        q_minor = swap ? a_minor_pos : b_minor_pos;
        const int64_t p0 = snap(p_major + po - offset), q0 = snap(q_major + qo - offset);
        const int64_t p1 = snap(p_minor + po * slope - offset),
                      q1 = snap(q_minor + qo * slope - offset);
        std::array<int64_t, 4>& major = x_major ? X : Y;
        std::array<int64_t, 4>& minor = x_major ? Y : X;
        major = {p0, q0, q0, p0};
        minor = {p1 - half_width, q1 - half_width, q1 + half_width, p1 + half_width};
        // GL 2.1 §3.4.1: t measured along the major axis only.
        if (x_major) {
            along_x = dx * (1.0f + slope * slope);
            along_y = 0.0f;
        } else {
            along_x = 0.0f;
            along_y = dy * (1.0f + slope * slope);
        }
    }

    // The inputs' planes: through the first endpoint, varying along the line.
    LinePlanes planes;
    PlaneSetup& s = planes.setup;
    s.id = {a.id, b.id, b.id};
    s.inv_w = {a.inv_w, b.inv_w, b.inv_w};
    s.x0c = ax - 0.5f;
    s.y0c = ay - 0.5f;
    s.line = true;
    s.dx01 = along_x;
    s.dy01 = along_y;
    s.dx20 = 1.0f / length2;
    s.dy20 = 0.0f;
    planes.z = make_plane(s, a.z, b.z, b.z);

    // Back to window coordinates for the two triangles of the parallelogram.
    auto corner = [&](size_t i) {
        WindowVertex c = a;
        c.sy = std::numeric_limits<float>::quiet_NaN();
        c.x = float(X[i]) / one + offset;
        c.y = setup_y(float(Y[i]) / one + offset);
        return c;
    };
    RasterPrim base;
    base.front = true;
    base.provoking = provoking;
    raster({corner(0), corner(1), corner(2)}, base, prims, quads, &planes);
    raster({corner(0), corner(2), corner(3)}, base, prims, quads, &planes);
}

void Rasterizer::point(const WindowVertex& v, float size, std::vector<RasterPrim>& prims,
                       std::vector<Quad>& quads, uint32_t provoking) {
    const float h = std::max(size, 1.0f) * 0.5f;
    auto at = [&](float x, float y) {
        WindowVertex w = v;
        w.x += x;
        w.y += y;
        w.sy = std::numeric_limits<float>::quiet_NaN();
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
        // them: from the position snapped to the subpixel grid, in its y-down
        // rows for a window-system framebuffer, where its bottom edge rule
        // takes one subpixel off y first.
        const int64_t w = std::max<int64_t>(1, std::llround(size));
        const int64_t one = int64_t(1) << bits_;
        auto first = [&](float c, int64_t adjust) {
            const int64_t f = int64_t(std::nearbyint(float(one) * c)) - adjust;
            // An arithmetic shift: the floor of a negative position too.
            return (w % 2 ? f >> bits_ : (f + one / 2) >> bits_) - (w % 2 ? (w - 1) / 2 : w / 2);
        };
        const int64_t x0 = first(v.x, 0);
        int64_t y0 = first(setup_space_y(v), flip_height_ ? 1 : 0);
        if (flip_height_) y0 = flip_height_ - (y0 + w);  // back to y-up rows
        // The square's sides on pixel edges: every centre is strictly inside or outside.
        const float l = float(x0), r = float(x0 + w), b = float(y0), t = float(y0 + w);
        auto corner = [&](float x, float y) {
            WindowVertex c = v;
            c.x = x;
            c.y = y;
            c.sy = std::numeric_limits<float>::quiet_NaN();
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
        y[i] = setup_space_y(w);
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
                        std::vector<RasterPrim>& prims, std::vector<Quad>& quads,
                        const LinePlanes* line) {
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
    const PlaneSetup setup =
        line ? line->setup : plane_setup(v, flip_height_ ? area < 0 : area > 0);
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
    prim.dzdx = line ? line->z.dx : static_cast<float>(dzdx);
    prim.dzdy = line ? line->z.dy : static_cast<float>(dzdy);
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
                    // Built in its place in the list (a quad built on the
                    // stack and copied stalled on store forwarding: its
                    // fields stored apart, then loaded 16 bytes at a time).
                    Quad& q = quads.emplace_back();
                    q.x = qx;
                    q.y = qy;
                    q.cover = 0;
                    q.prim = prim_index;
                    // The edges at the quad's lower-left pixel; the other
                    // three are a step in x, in y or both away (exact).
                    const int64_t base[3] = {edge(0, qx, qy), edge(1, qx, qy), edge(2, qx, qy)};
                    const bool quad_in_bounds = qx >= bounds_.x0 && qx + 1 < bounds_.x1 &&
                                                qy >= bounds_.y0 && qy + 1 < bounds_.y1;
                    for (int p = 0; p < 4; ++p) {
                        const int32_t px = qx + (p & 1), py = qy + (p >> 1);
                        auto at = [&](int i) {
                            return base[i] + ((p & 1) ? ex[i] : 0) + ((p >> 1) ? ey[i] : 0);
                        };
                        const int64_t w0 = at(0), w1 = at(1), w2 = at(2);
                        const bool in_bounds =
                            quad_in_bounds || (px >= bounds_.x0 && px < bounds_.x1 &&
                                               py >= bounds_.y0 && py < bounds_.y1);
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
                        if (line) {
                            // A line's depth is its plane along the segment.
                            q.z[p] = line->z.at(float(px),
                                                float(flip_height_ ? flip_height_ - 1 - py : py));
                            continue;
                        }
                        const float l1 = static_cast<float>(double(w1) * inv_area);
                        const float l2 = static_cast<float>(double(w2) * inv_area);
                        // §14.6.1's a z_a + b z_b + c z_c, written as a plane
                        // through z0 (as hardware and llvmpipe evaluate it) so
                        // that a triangle of one depth has exactly that depth
                        // everywhere: rounding noise would otherwise turn
                        // depth ties between coplanar surfaces into speckle.
                        q.z[p] = z0 + l1 * (z1 - z0) + l2 * (z2 - z0);
                    }
                    if (!q.cover) {
                        quads.pop_back();
                        continue;
                    }
                    ++stats_.quads;
                    stats_.pixels += static_cast<uint64_t>(__builtin_popcount(q.cover));
                    for (int p = 0; p < 4; ++p)
                        stats_.samples += static_cast<uint64_t>(__builtin_popcount(q.smask[p]));
                }
            }
        }
    }
}

}  // namespace gpusim::func
