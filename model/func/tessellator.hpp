#pragma once

// The fixed-function tessellation primitive generator (plain C++), after the
// OpenGL 4.6 core specification, section 11.2.2 "Tessellation Primitive
// Generation": triangle, quad and isoline domains; equal, fractional-odd and
// fractional-even spacing with the clamping and rounding rules; inner and
// outer levels; cw/ccw winding; point mode; and the discarding of a patch
// whose relevant outer levels are <= 0 or NaN.
//
// Where the specification leaves a choice to the implementation:
// - fractional spacing places points as Mesa's tessellator (the Direct3D 11
//   reference design) does, so that frames agree with llvmpipe's: each point
//   of a half edge moves linearly between its places at the two neighbouring
//   whole segment counts, and the two shorter segments sit where the point
//   the larger count adds goes (see subdivide());
// - quads: the first inner level sets the number of segments along u (the
//   v = 0 and v = 1 edges) and the second along v, as llvmpipe does: on a
//   terrain capture with inner levels (9, 1), this reading matches its frames
//   at 38 dB and the other at 26 dB; the outer levels are
//   the u = 0, v = 0, u = 1 and v = 1 edges in that order;
// - the triangulation is Mesa's too: concentric rings, the border joined to
//   the first inner ring by the reference design's transition (each half edge
//   walked in the order a growing level adds points), ring to ring by
//   trapezoids whose diagonals mirror about each edge's middle, and a strip of
//   quads (quads) or a triangle (triangles) left at the centre by an odd
//   level. A displaced surface shows it: a terrain whose evaluation shader
//   samples a height map with a checkerboard at level 0 matched llvmpipe's
//   frames at 30 dB with the vertices joined in order along each edge, and
//   at 70 dB so.
// Domain coordinates use the lower-left origin of OpenGL: a triangle is
// counter-clockwise when u0 v1 - u1 v0 + u1 v2 - u2 v1 + u2 v0 - u0 v2 > 0.

#include <cstddef>
#include <cstdint>
#include <vector>

namespace gpusim::func {

enum class TessDomain : uint8_t { Triangles, Quads, Isolines };
enum class TessSpacing : uint8_t { Equal, FractionalOdd, FractionalEven };

struct TessParams {
    TessDomain domain = TessDomain::Triangles;
    TessSpacing spacing = TessSpacing::Equal;
    bool cw = false;          // vertex order of generated triangles (GL default: ccw)
    bool point_mode = false;  // one point per distinct vertex instead of triangles or lines
    float outer[4] = {1, 1, 1, 1};
    float inner[2] = {1, 1};
    int max_level = 64;  // GL_MAX_TESS_GEN_LEVEL
};

struct TessCoord {
    float u = 0, v = 0, w = 0;  // w = 1 - u - v for triangles, 0 otherwise
    bool operator==(const TessCoord&) const = default;
};

struct TessOutput {
    enum class Prim : uint8_t { Points, Lines, Triangles };
    Prim prim = Prim::Triangles;
    bool discarded = false;
    std::vector<TessCoord> coords;  // each distinct vertex once
    std::vector<uint32_t> indices;  // 1, 2 or 3 per primitive, into coords
    size_t primitives() const {
        return prim == Prim::Points  ? indices.size()
               : prim == Prim::Lines ? indices.size() / 2
                                     : indices.size() / 3;
    }
};

// An edge's subdivision under a spacing: the clamped level f and the segment
// count n (section 11.2.2's rounding), and the n + 1 positions in [0, 1],
// symmetric (position i is exactly 1 - position n - i).
struct EdgeSubdivision {
    float clamped = 1;
    int segments = 1;
    std::vector<float> points;
};
EdgeSubdivision subdivide(float level, TessSpacing spacing, int max_level);

TessOutput tessellate(const TessParams& p);

}  // namespace gpusim::func
