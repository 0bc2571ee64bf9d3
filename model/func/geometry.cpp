#include "func/geometry.hpp"

#include <GLES3/gl32.h>

#include <cmath>

namespace gpusim::func {

void assemble(uint32_t mode, const uint32_t* r, uint32_t n, std::vector<Primitive>& out,
              bool first_vertex) {
    // GL 4.6 Table 13.2: the provoking vertex of each primitive, by the
    // convention: `first` and `last` are its first and last vertices in the
    // order given (a strip's odd triangles swap two for their winding only).
    auto add = [&](uint32_t a, uint32_t b, uint32_t c, uint8_t count, uint32_t first,
                   uint32_t last) {
        out.push_back({{a, b, c}, count, first_vertex ? first : last});
    };
    switch (mode) {
        case GL_POINTS:
            for (uint32_t i = 0; i < n; ++i) add(r[i], 0, 0, 1, r[i], r[i]);
            break;
        case GL_LINES:
            for (uint32_t i = 0; i + 1 < n; i += 2) add(r[i], r[i + 1], 0, 2, r[i], r[i + 1]);
            break;
        case GL_LINE_STRIP:
            for (uint32_t i = 0; i + 1 < n; ++i) add(r[i], r[i + 1], 0, 2, r[i], r[i + 1]);
            break;
        case GL_LINE_LOOP:
            if (n < 2) break;
            for (uint32_t i = 0; i + 1 < n; ++i) add(r[i], r[i + 1], 0, 2, r[i], r[i + 1]);
            add(r[n - 1], r[0], 0, 2, r[n - 1], r[0]);
            break;
        case GL_TRIANGLES:
            for (uint32_t i = 0; i + 2 < n; i += 3)
                add(r[i], r[i + 1], r[i + 2], 3, r[i], r[i + 2]);
            break;
        case GL_TRIANGLE_STRIP:
            // ES 3.2 §10.1.6: odd triangles swap their first two vertices to keep the winding.
            for (uint32_t i = 0; i + 2 < n; ++i) {
                if (i % 2 == 0)
                    add(r[i], r[i + 1], r[i + 2], 3, r[i], r[i + 2]);
                else
                    add(r[i + 1], r[i], r[i + 2], 3, r[i], r[i + 2]);
            }
            break;
        case GL_TRIANGLE_FAN:
            // Table 13.2: the first convention takes vertex i + 1, not the hub.
            for (uint32_t i = 1; i + 1 < n; ++i) add(r[0], r[i], r[i + 1], 3, r[i], r[i + 1]);
            break;
        // Without a geometry shader the adjacent vertices are read and
        // dropped (GL 4.6 §10.1.11-10.1.14, Table 10.1).
        case GL_LINES_ADJACENCY:
            for (uint32_t i = 0; i + 3 < n; i += 4)
                add(r[i + 1], r[i + 2], 0, 2, r[i + 1], r[i + 2]);
            break;
        case GL_LINE_STRIP_ADJACENCY:
            for (uint32_t i = 0; i + 3 < n; ++i) add(r[i + 1], r[i + 2], 0, 2, r[i + 1], r[i + 2]);
            break;
        case GL_TRIANGLES_ADJACENCY:
            for (uint32_t i = 0; i + 5 < n; i += 6)
                add(r[i], r[i + 2], r[i + 4], 3, r[i], r[i + 4]);
            break;
        case GL_TRIANGLE_STRIP_ADJACENCY:
            // Triangle i: vertices 2i+1, 2i+3, 2i+5 (1-based), the first two
            // swapped when i is odd.
            for (uint32_t i = 0; n >= 6 && i < (n - 4) / 2; ++i) {
                if (i % 2 == 0)
                    add(r[2 * i], r[2 * i + 2], r[2 * i + 4], 3, r[2 * i], r[2 * i + 4]);
                else
                    add(r[2 * i + 2], r[2 * i], r[2 * i + 4], 3, r[2 * i], r[2 * i + 4]);
            }
            break;
        default:
            break;
    }
}

WindowVertex Clipper::to_window(const VertexStore& vs, uint32_t id, const Viewport& vp) {
    const float* c = vs.clip(id);
    const float inv_w = 1.0f / c[3];
    WindowVertex w;
    // The scales and translations of Mesa's _mesa_get_viewport_xform, applied
    // as llvmpipe's draw module applies them (draw_llvm.c generate_viewport:
    // one fused multiply-add, lp_build_fmuladd, after the product with 1/w).
    // The rounding matters to lines: their end pixels are chosen from the
    // unsnapped coordinates.
    const float half_w = 0.5f * vp.w, half_h = 0.5f * vp.h;
    w.x = std::fma(c[0] * inv_w, half_w, half_w + vp.x);
    if (vp.flip_height != 0) {
        // st_atom_viewport.c inverts y for a window-system framebuffer.
        w.sy = std::fma(c[1] * inv_w, -half_h, vp.flip_height - (half_h + vp.y));
        w.y = vp.flip_height - w.sy;
    } else {
        w.y = std::fma(c[1] * inv_w, half_h, half_h + vp.y);
        w.sy = w.y;
    }
    w.z = vp.zero_to_one
              ? std::fma(c[2] * inv_w, vp.far - vp.near, vp.near)
              : std::fma(c[2] * inv_w, (vp.far - vp.near) * 0.5f, (vp.near + vp.far) * 0.5f);
    w.inv_w = inv_w;
    w.id = id;
    return w;
}

namespace {

constexpr int kVolumePlanes = 7;  // near, far, the guard band's four, w > 0
constexpr int kPlanes = kVolumePlanes + 8;

float signed_area(const WindowVertex& a, const WindowVertex& b, const WindowVertex& c) {
    return (b.x - a.x) * (c.y - a.y) - (c.x - a.x) * (b.y - a.y);
}

}  // namespace

void Clipper::distances(const VertexStore& vs, uint32_t v, float gb, bool zero_to_one,
                        float* d) const {
    const float* c = vs.clip(v);
    d[0] = zero_to_one ? c[2] : c[3] + c[2];  // near:  z >= -w (z >= 0 for GL_ZERO_TO_ONE)
    d[1] = c[3] - c[2];                       // far:   z <=  w
    d[2] = gb * c[3] + c[0];                  // guard band left
    d[3] = gb * c[3] - c[0];                  // right
    d[4] = gb * c[3] + c[1];                  // bottom
    d[5] = gb * c[3] - c[1];                  // top
    d[6] = c[3] - 1e-6f;                      // w > 0
    for (int i = 0; i < kPlanes - kVolumePlanes; ++i)
        d[kVolumePlanes + i] = (user_mask_ >> i) & 1 ? vs.attr(v)[user_slot_ + uint32_t(i)] : 1.0f;
}

uint32_t Clipper::outcode(const VertexStore& vs, uint32_t v, float gb, bool zero_to_one) const {
    float d[kPlanes];
    distances(vs, v, gb, zero_to_one, d);
    uint32_t code = 0;
    for (int p = 0; p < kPlanes; ++p)
        if (d[p] < 0.0f) code |= 1u << p;
    return code;
}

uint32_t Clipper::between(VertexStore& vs, uint32_t a, uint32_t b, float t) {
    const uint32_t v = vs.add();  // may move the added vertices: pointers after it
    ++stats_.new_vertices;
    const float* ca = vs.clip(a);
    const float* cb = vs.clip(b);
    float* cv = vs.clip(v);
    for (int k = 0; k < 4; ++k) cv[k] = ca[k] + t * (cb[k] - ca[k]);
    vs.point_size(v) = vs.point_size(a);
    const float* aa = vs.attr(a);
    const float* ab = vs.attr(b);
    float* av = vs.attr(v);
    for (uint32_t s = 0; s < vs.slots(); ++s) av[s] = aa[s] + t * (ab[s] - aa[s]);
    return v;
}

void Clipper::triangle(VertexStore& vs, const Primitive& p, const Viewport& vp, bool ccw_front,
                       uint32_t cull, std::vector<std::array<WindowVertex, 3>>& out, bool& front,
                       uint8_t edges, std::vector<uint8_t>* out_edges) {
    const uint32_t c0 = outcode(vs, p.v[0], guard_band_, vp.zero_to_one),
                   c1 = outcode(vs, p.v[1], guard_band_, vp.zero_to_one),
                   c2 = outcode(vs, p.v[2], guard_band_, vp.zero_to_one);
    if (c0 & c1 & c2) {
        ++stats_.rejected;
        return;
    }
    poly_.assign({p.v[0], p.v[1], p.v[2]});
    flags_.assign({uint8_t(edges & 1), uint8_t((edges >> 1) & 1), uint8_t((edges >> 2) & 1)});
    if (c0 | c1 | c2) {
        ++stats_.clipped;
        // Sutherland-Hodgman against each plane a vertex is outside of.
        const uint32_t all = c0 | c1 | c2;
        for (int plane = 0; plane < kPlanes && poly_.size() >= 3; ++plane) {
            if (!(all & (1u << plane))) continue;
            next_.clear();
            next_flags_.clear();
            for (size_t i = 0; i < poly_.size(); ++i) {
                const uint32_t a = poly_[i], b = poly_[(i + 1) % poly_.size()];
                float da[kPlanes], db[kPlanes];
                distances(vs, a, guard_band_, vp.zero_to_one, da);
                distances(vs, b, guard_band_, vp.zero_to_one, db);
                if (da[plane] >= 0) {
                    next_.push_back(a);
                    next_flags_.push_back(flags_[i]);
                }
                if ((da[plane] >= 0) != (db[plane] >= 0)) {
                    // The new vertex at the crossing; every attribute is
                    // interpolated linearly in clip space. Leaving, its edge
                    // runs along the plane; entering, along a -> b.
                    const float t = da[plane] / (da[plane] - db[plane]);
                    next_.push_back(between(vs, a, b, t));
                    next_flags_.push_back(da[plane] >= 0 ? uint8_t(plane >= kVolumePlanes)
                                                         : flags_[i]);
                }
            }
            poly_.swap(next_);
            flags_.swap(next_flags_);
        }
        if (poly_.size() < 3) {
            ++stats_.rejected;
            return;
        }
    }
    // Window coordinates, facing from the polygon's signed area (§14.6.1).
    std::vector<WindowVertex> w;
    w.reserve(poly_.size());
    for (uint32_t id : poly_) w.push_back(to_window(vs, id, vp));
    float area = 0.0f;
    for (size_t i = 1; i + 1 < w.size(); ++i) area += signed_area(w[0], w[i], w[i + 1]);
    if (area == 0.0f || !std::isfinite(area)) {
        ++stats_.culled;
        return;
    }
    front = (area > 0.0f) == ccw_front;
    if ((cull == GL_FRONT_AND_BACK) || (cull == GL_FRONT && front) || (cull == GL_BACK && !front)) {
        ++stats_.culled;
        return;
    }
    for (size_t i = 1; i + 1 < w.size(); ++i) {
        out.push_back({w[0], w[i], w[i + 1]});
        // Fan triangle i's edges: w0 -> wi is the polygon's only for the
        // first, wi -> wi+1 always, wi+1 -> w0 only for the last.
        if (out_edges)
            out_edges->push_back(uint8_t((i == 1 ? flags_[0] : 0) | flags_[i] << 1 |
                                         (i + 2 == w.size() ? flags_[i + 1] << 2 : 0)));
    }
}

bool Clipper::line(VertexStore& vs, const Primitive& p, const Viewport& vp, WindowVertex out[2]) {
    const uint32_t c0 = outcode(vs, p.v[0], 1.0f, vp.zero_to_one),
                   c1 = outcode(vs, p.v[1], 1.0f, vp.zero_to_one);
    if (c0 & c1) {
        ++stats_.rejected;
        return false;
    }
    uint32_t a = p.v[0], b = p.v[1];
    if (c0 | c1) {
        ++stats_.clipped;
        float t0 = 0.0f, t1 = 1.0f;
        float da[kPlanes], db[kPlanes];
        distances(vs, a, 1.0f, vp.zero_to_one, da);
        distances(vs, b, 1.0f, vp.zero_to_one, db);
        for (int pl = 0; pl < kPlanes; ++pl) {
            if (da[pl] < 0 && db[pl] < 0) {
                ++stats_.rejected;
                return false;
            }
            if (da[pl] < 0) t0 = std::max(t0, da[pl] / (da[pl] - db[pl]));
            if (db[pl] < 0) t1 = std::min(t1, da[pl] / (da[pl] - db[pl]));
        }
        if (t0 >= t1) {
            ++stats_.rejected;
            return false;
        }
        const uint32_t na = t0 > 0.0f ? between(vs, a, b, t0) : a;
        const uint32_t nb = t1 < 1.0f ? between(vs, a, b, t1) : b;
        a = na;
        b = nb;
    }
    out[0] = to_window(vs, a, vp);
    out[1] = to_window(vs, b, vp);
    return true;
}

bool Clipper::point(VertexStore& vs, const Primitive& p, const Viewport& vp, WindowVertex& out) {
    // A point is kept when its vertex is inside the clip volume and
    // discarded otherwise (ES 3.2 §12.4), so a wide point vanishes whole.
    const uint32_t c = outcode(vs, p.v[0], 1.0f, vp.zero_to_one);
    if (c) {
        ++stats_.rejected;
        return false;
    }
    out = to_window(vs, p.v[0], vp);
    return true;
}

}  // namespace gpusim::func
