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

#include <array>
#include <cstdint>
#include <vector>

#include "func/geometry.hpp"

namespace gpusim::func {

// What the fragment stage needs of a primitive.
struct RasterPrim {
    std::array<uint32_t, 3> id;  // VertexStore ids, in the triangle's (counter-clockwise) order
    std::array<float, 3> inv_w;
    uint32_t provoking;
    bool front;
    float dzdx = 0, dzdy = 0;   // window z slope, for polygon offset
    uint32_t primitive_id = 0;  // its Primitive's id (gl_PrimitiveID)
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
    uint32_t prim;       // index into the primitive list
    float l1[4], l2[4];  // screen-space barycentrics of vertices 1 and 2 per pixel
    float z[4];          // window depth per pixel
};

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
    void raster(std::array<WindowVertex, 3> v, const RasterPrim& base,
                std::vector<RasterPrim>& prims, std::vector<Quad>& quads);
    uint32_t bits_;
    bool bottom_left_ = false;
    uint32_t samples_ = 1;
    Rect bounds_;
    RasterStats stats_;
};

}  // namespace gpusim::func
