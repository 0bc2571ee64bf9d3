#pragma once

// Post-vertex-shading geometry: the shaded-vertex store, primitive assembly
// for every GL mode, clipping against the view volume in homogeneous
// coordinates (OpenGL ES 3.2 §12.4), face culling, and the perspective divide
// and viewport transform (§12.5).

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <memory>
#include <vector>

namespace gpusim::func {

// Shaded vertices: clip position, point size, then `slots` varying scalars
// (slot = location * 4 + component). The vertex shader's outputs come first
// (size_base): their storage never moves while the vertices added after
// them (the clipper's, the tessellator's) grow theirs, so host threads may
// shade vertex batches while earlier primitives are clipped.
class VertexStore {
  public:
    void reset(uint32_t slots) {
        slots_ = slots;
        stride_ = 5 + slots;
        extra_.clear();
        base_n_ = 0;
    }
    // Vertices 0 .. n-1, before any add(): zeros if `zeroed`, else left for
    // zero_row() to clear each one before its shader's outputs are stored
    // (on the thread that shades its batch, which is about to write it).
    void size_base(uint32_t n, bool zeroed) {
        const size_t need = size_t(n) * stride_;
        if (!base_ || need > base_capacity_) {  // (a moved-from store has none)
            base_.reset(new float[need]);       // uninitialised: see zero_row()
            base_capacity_ = need;
        }
        base_n_ = n;
        if (zeroed) std::fill_n(base_.get(), need, 0.0f);
    }
    void zero_row(uint32_t v) { std::fill_n(row(v), stride_, 0.0f); }
    // Adds n vertices of zeros after every other; returns the first one's
    // id. It may move the added vertices (not the base ones): pointers to
    // them are not kept across it.
    uint32_t add(uint32_t n = 1) {
        const uint32_t first = size();
        extra_.resize(extra_.size() + size_t(n) * stride_, 0.0f);
        return first;
    }
    float* clip(uint32_t v) { return row(v); }
    const float* clip(uint32_t v) const { return row(v); }
    float& point_size(uint32_t v) { return row(v)[4]; }
    float* attr(uint32_t v) { return row(v) + 5; }
    const float* attr(uint32_t v) const { return row(v) + 5; }
    uint32_t slots() const { return slots_; }
    uint32_t size() const {
        return base_n_ + (stride_ ? static_cast<uint32_t>(extra_.size() / stride_) : 0);
    }

  private:
    float* row(uint32_t v) {
        return v < base_n_ ? base_.get() + size_t(v) * stride_
                           : extra_.data() + size_t(v - base_n_) * stride_;
    }
    const float* row(uint32_t v) const { return const_cast<VertexStore*>(this)->row(v); }
    uint32_t slots_ = 0, stride_ = 5, base_n_ = 0;
    std::unique_ptr<float[]> base_;
    size_t base_capacity_ = 0;
    std::vector<float> extra_;
};

// Splits a sequence of vertex references into primitives of `mode`
// (GL_POINTS .. GL_TRIANGLE_FAN). Each primitive lists its vertices in the
// order that gives its winding, and the provoking (last, per GL) vertex.
struct Primitive {
    uint32_t v[3];
    uint8_t count;  // 1 point, 2 line, 3 triangle
    uint32_t provoking;
    // gl_PrimitiveID for the fragment shader (GL 4.6 §15.2.2): the draw's
    // primitive count in its instance, the patch number of a tessellated
    // draw, or what the geometry shader wrote.
    uint32_t id = 0;
};
// With `first_vertex`, each primitive's provoking vertex is its first
// (GL_FIRST_VERTEX_CONVENTION, GL 4.6 Table 13.2) instead of its last.
void assemble(uint32_t mode, const uint32_t* refs, uint32_t n, std::vector<Primitive>& out,
              bool first_vertex = false);

struct Viewport {
    float x = 0, y = 0, w = 0, h = 0;
    float near = 0, far = 1;
    // glClipControl's depth mode (GL 4.6 §13.8): clip-space z from 0 to w
    // (GL_ZERO_TO_ONE) instead of from -w to w, mapped to the depth range
    // without the halving.
    bool zero_to_one = false;
    // Not 0: the setup space runs y down from this height (a window-system
    // framebuffer, whose y Mesa's state tracker flips; WindowVertex::sy).
    float flip_height = 0;
};

// A vertex in window coordinates.
struct WindowVertex {
    float x, y, z, inv_w;
    uint32_t id;  // in the VertexStore
    // y in the rasterizer's setup space, as the viewport transform rounded it
    // there (it is y, unless Viewport::flip_height flips the space); NaN
    // where only y is known, and the setup space is then found from y.
    float sy = std::numeric_limits<float>::quiet_NaN();
};

struct ClipStats {
    uint64_t clipped = 0;       // primitives that needed clipping
    uint64_t rejected = 0;      // trivially outside
    uint64_t culled = 0;        // removed by face culling or zero area
    uint64_t new_vertices = 0;  // made by the clipper
};

class Clipper {
  public:
    // `guard_band` is the x/y extent, in multiples of w, beyond which
    // primitives are clipped; inside it the rasterizer's scissor to the
    // viewport does the job.
    explicit Clipper(float guard_band = 8.0f) : guard_band_(guard_band) {}

    // Clips a triangle and appends window-space triangles (a fan when
    // clipping made a polygon) to `out`. `front` gets the facing of the
    // triangle; the ones culled by `cull` (0 none, or GL_FRONT, GL_BACK,
    // GL_FRONT_AND_BACK) are dropped.
    //
    // Edge flags (GL 2.1 §2.6.2, for polygon modes GL_LINE and GL_POINT):
    // bit k of `edges` says whether the edge from vertex k to vertex k + 1
    // (mod 3) is a boundary edge. With `out_edges`, each triangle appended
    // gets its own three bits: an edge of a fan that clipping made is one
    // where it lies on a boundary edge (or on a user clip plane, where Mesa,
    // after NVIDIA, shows the new edge; on the view volume it does not).
    void triangle(VertexStore& vs, const Primitive& p, const Viewport& vp, bool ccw_front,
                  uint32_t cull, std::vector<std::array<WindowVertex, 3>>& out, bool& front,
                  uint8_t edges = 7, std::vector<uint8_t>* out_edges = nullptr);
    // Lines and points: clipped against the view volume (near and far for
    // points, all planes for lines).
    bool line(VertexStore& vs, const Primitive& p, const Viewport& vp, WindowVertex out[2]);
    bool point(VertexStore& vs, const Primitive& p, const Viewport& vp, WindowVertex& out);

    const ClipStats& stats() const { return stats_; }
    void reset_stats() { stats_ = {}; }
    // User clip planes (GL 4.6 §13.7): bit i of `mask` clips where the
    // vertex's varying slot `slot` + i (its gl_ClipDistance[i]) is negative.
    void set_user_planes(uint32_t mask, uint32_t slot) {
        user_mask_ = mask;
        user_slot_ = slot;
    }

    static WindowVertex to_window(const VertexStore& vs, uint32_t id, const Viewport& vp);

  private:
    // A new vertex at t along a -> b: position, point size of a, and every
    // attribute interpolated linearly in clip space.
    uint32_t between(VertexStore& vs, uint32_t a, uint32_t b, float t);
    // Signed distances to every plane (view volume, guard band, w > 0, then
    // the user planes); a vertex is inside where all are >= 0.
    void distances(const VertexStore& vs, uint32_t v, float gb, bool zero_to_one, float* d) const;
    uint32_t outcode(const VertexStore& vs, uint32_t v, float gb, bool zero_to_one) const;
    float guard_band_;
    uint32_t user_mask_ = 0, user_slot_ = 0;
    ClipStats stats_;
    std::vector<uint32_t> poly_, next_;
    std::vector<uint8_t> flags_, next_flags_;  // the edge from each vertex of poly_ is a boundary
};

}  // namespace gpusim::func
