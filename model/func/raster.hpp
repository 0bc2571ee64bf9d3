#pragma once

// Triangle setup and traversal. Vertices snap to a fixed-point grid of
// 2^subpixel_bits steps per pixel; edge functions are exact 64-bit integers
// evaluated at pixel centres (OpenGL ES 3.2 §14.6.1: "the pixel's centre").
// A sample exactly on an edge belongs to the triangle only when that edge is
// a top or left edge, so triangles that share an edge cover each pixel on it
// once. Traversal walks 8x8-pixel tiles in 2x2 quads; a quad with any
// covered pixel is emitted, its other pixels becoming helper lanes.
// With multisampling the same edge functions are evaluated at each sample.
// Lines and points are rasterized as the parallelogram and square the
// specification describes (§14.4, §14.5), as pairs of triangles.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

#include "func/geometry.hpp"

namespace gpusim::func {

// Attribute setup: each input becomes a plane a(x, y) = a0 + x dadx + y dady
// over pixel indices, as hardware interpolators and the reference (llvmpipe's
// lp_state_setup.c and lp_bld_interp.c) evaluate them. The planes are made
// from the vertices in `id` order, in the setup space: window coordinates,
// with y down from the top of a window-system framebuffer (Mesa's state
// tracker flips those, not framebuffer objects). x0c, y0c are vertex 0's
// position less the half pixel to the centre; the edge vectors
// (dx01 = x0 - x1, dx20 = x2 - x0, ...) are divided by the doubled area.
//
// A line's inputs are set up from its two endpoints instead (lp_setup_line.c's
// setup_line_coefficients), with `line` set: id = {a, b, b}, x0c and y0c
// from a, dx01 and dy01 the direction the planes vary in (lp_line_info's dx,
// dy) and dx20 one over the squared length.
struct PlaneSetup {
    std::array<uint32_t, 3> id;  // VertexStore ids, in setup order
    std::array<float, 3> inv_w;
    float x0c, y0c, dx01, dy01, dx20, dy20;
    bool line = false;
};

// a * b + c rounded once, as the reference's interpolators (LLVM's fmuladd,
// an FMA on hosts with one) compute it. A float product is exact in double;
// the double sum rounds again only on a tie at float precision.
inline float fmuladd(float a, float b, float c) {
    return static_cast<float>(double(a) * double(b) + double(c));
}

// One input's plane coefficients. lp_bld_interp.c evaluates
// a0 + x dadx + y dady as fmuladd(dady, y, fmuladd(dadx, x, a0)).
struct Plane {
    float a0, dx, dy;
    float at(float x, float y) const { return fmuladd(dy, y, fmuladd(dx, x, a0)); }
};

// The plane through three values given in setup order (lp_state_setup.c's
// calc_coef4, operation for operation in single precision).
inline Plane make_plane(const PlaneSetup& s, float a0, float a1, float a2) {
    const float da01 = a0 - a1, da20 = a2 - a0;
    Plane p;
    if (s.line) {
        // linear_coef: da * dx * (1 / length^2), rounded in that order.
        p.dx = da01 * s.dx01 * s.dx20;
        p.dy = da01 * s.dy01 * s.dx20;
    } else {
        p.dx = da01 * s.dy20 - da20 * s.dy01;
        p.dy = da20 * s.dx01 - da01 * s.dx20;
    }
    p.a0 = a0 - (p.dx * s.x0c + p.dy * s.y0c);
    return p;
}

// A line's input planes, in place of those of the triangles that cover it:
// its setup and its depth plane (GL 2.1 §3.4.1's t along the segment).
struct LinePlanes {
    PlaneSetup setup;
    Plane z;
};

// What the fragment stage needs of a primitive.
struct RasterPrim {
    PlaneSetup setup;  // the vertices (VertexStore ids) and their planes' geometry
    uint32_t provoking;
    bool front;
    float dzdx = 0, dzdy = 0;  // window z slope, for polygon offset
    bool offset = false;       // polygon offset applies: z_offset is added to its depths
    float z_offset = 0;
    uint32_t primitive_id = 0;  // its Primitive's id (gl_PrimitiveID)
    uint32_t layer = 0;         // the layer of a layered framebuffer it draws into
    bool is_point = false;
    float px = 0, py = 0, psize = 1;  // point centre and size
};

// Pixels covered in a 2x2 quad: bit 0 (x, y), 1 (x+1, y), 2 (x, y+1), 3 (x+1, y+1).
// With multisampling, smask[p] has a bit per covered sample of pixel p and
// cover a bit per pixel with any covered sample; single-sampled, smask[p]
// is 1 where the pixel is covered.
struct Quad {
    int32_t x, y;  // the lower-left pixel, both even
    uint8_t cover;
    uint8_t smask[4];
    // Per-sample shading (GL 4.6 §14.3.1.1): the one sample of smask this
    // quad's invocations shade; kEverySample when they shade whole pixels.
    static constexpr uint8_t kEverySample = 0xff;
    uint8_t sample = kEverySample;
    uint32_t prim;  // index into the primitive list
    float z[4];     // window depth per pixel
};

// A quad pixel's window depth at an offset (ox, oy) from its centre (a
// sample's position), along its primitive's depth slopes, within [0, 1].
inline float depth_at(const Quad& q, uint32_t p, float dzdx, float dzdy, float ox, float oy) {
    return std::clamp(q.z[p] + dzdx * ox + dzdy * oy, 0.0f, 1.0f);
}

struct RasterStats {
    uint64_t triangles = 0;  // set up
    uint64_t tiles = 0;      // 8x8 tiles visited
    uint64_t quads = 0;      // emitted
    uint64_t pixels = 0;     // covered
    uint64_t samples = 0;    // covered samples (= pixels when single-sampled)
};

struct Rect {
    int32_t x0 = 0, y0 = 0, x1 = 0, y1 = 0;  // [x0, x1) x [y0, y1)
};

class Rasterizer {
  public:
    explicit Rasterizer(uint32_t subpixel_bits = 8) : bits_(subpixel_bits) {}

    void set_bounds(Rect r) { bounds_ = r; }
    // Samples per pixel of the render targets (1, 2, 4 or 8): coverage is
    // then tested at each sample's position (gcs::sample_position) instead
    // of the pixel's centre (ES 3.2 §14.3.1 "Multisampling").
    void set_samples(uint32_t n) { samples_ = n; }
    // Which edges own the pixel centres exactly on them: left and top
    // (false), or left and bottom (true); y is up in window coordinates.
    void set_bottom_left(bool b) { bottom_left_ = b; }
    // The attribute setup space (PlaneSetup): y runs down from `flip_height`
    // when it is not 0 (a window-system framebuffer of that height). A
    // triangle clockwise there is set up from vertices (1, 0, 2), or (0, 2,
    // 1) with the first-vertex convention, as llvmpipe's triangle setup
    // reorders them, so its planes round as the reference's do.
    void set_setup_space(int32_t flip_height, bool provoking_first) {
        flip_height_ = flip_height;
        provoking_first_ = provoking_first;
    }
    int32_t flip_height() const { return flip_height_; }
    // GL 2.1 §3.4.1's non-antialiased, non-sprite points (REG_POINT_LEGACY).
    void set_legacy_points(bool on) { legacy_points_ = on; }
    uint32_t samples() const { return samples_; }
    void triangle(const std::array<WindowVertex, 3>& v, bool front, uint32_t provoking,
                  std::vector<RasterPrim>& prims, std::vector<Quad>& quads);
    void line(const WindowVertex& a, const WindowVertex& b, float width, uint32_t provoking,
              std::vector<RasterPrim>& prims, std::vector<Quad>& quads);
    // Flat inputs come from `provoking` (a triangle's, in polygon mode
    // GL_POINT), or else the point's own vertex.
    void point(const WindowVertex& v, float size, std::vector<RasterPrim>& prims,
               std::vector<Quad>& quads, uint32_t provoking = UINT32_MAX);

    const RasterStats& stats() const { return stats_; }
    void reset_stats() { stats_ = {}; }
    uint32_t subpixel_bits() const { return bits_; }

  private:
    // A vertex's y in the setup space (WindowVertex::sy where it is known).
    float setup_space_y(const WindowVertex& w) const {
        if (!flip_height_) return w.y;
        return std::isnan(w.sy) ? float(flip_height_) - w.y : w.sy;
    }
    PlaneSetup plane_setup(const std::array<WindowVertex, 3>& v, bool clockwise) const;
    void raster(std::array<WindowVertex, 3> v, const RasterPrim& base,
                std::vector<RasterPrim>& prims, std::vector<Quad>& quads,
                const LinePlanes* line = nullptr);
    uint32_t bits_;
    bool bottom_left_ = false;
    int32_t flip_height_ = 0;
    bool provoking_first_ = false;
    bool legacy_points_ = false;
    uint32_t samples_ = 1;
    Rect bounds_;
    RasterStats stats_;
};

}  // namespace gpusim::func
