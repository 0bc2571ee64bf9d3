#pragma once

// The functional counters, per draw and summed per frame. Names follow the
// graphics APIs' pipeline statistics where they exist (ia_vertices,
// vs_invocations, c_primitives, ps_invocations). Each is a count of
// something the model did.

#include <cstdint>
#include <string_view>

namespace gpusim::func {

// X(name, unit, description)
#define GPUSIM_DRAW_COUNTERS(X)                                                                  \
    X(ia_vertices, "vertices", "vertices (indices) read by input assembly")                      \
    X(ia_primitives, "primitives", "primitives assembled")                                       \
    X(vs_invocations, "invocations", "vertex shader invocations (post-transform cache misses)")  \
    X(vs_cache_hits, "vertices", "vertices reused from the post-transform cache")                \
    X(vs_warps, "warps", "vertex shader warps run")                                              \
    X(attribute_fetches, "attributes", "vertex attributes fetched from memory")                  \
    X(c_invocations, "primitives", "primitives sent to clipping")                                \
    X(c_primitives, "primitives", "primitives leaving clipping (after fan splitting)")           \
    X(c_clipped, "primitives", "primitives that needed clipping")                                \
    X(c_rejected, "primitives", "primitives outside the view volume")                            \
    X(c_culled, "primitives", "primitives removed by face culling or zero area")                 \
    X(rs_triangles, "triangles", "triangles set up by the rasterizer")                           \
    X(rs_tiles, "tiles", "8x8 tiles the rasterizer visited")                                     \
    X(rs_quads, "quads", "2x2 quads with at least one covered pixel")                            \
    X(rs_pixels, "pixels", "pixels covered")                                                     \
    X(rs_samples, "samples", "samples covered (multisampling; the pixels when single-sampled)")  \
    X(hiz_tests, "quads", "quads tested against hierarchical Z")                                 \
    X(hiz_rejects, "quads", "quads rejected by hierarchical Z")                                  \
    X(early_z_tests, "pixels",                                                                   \
      "samples depth/stencil-tested before shading (one a pixel single-sampled)")                \
    X(early_z_kills, "pixels", "samples that failed the early depth/stencil test")               \
    X(late_z_tests, "pixels", "samples depth/stencil-tested after shading")                      \
    X(ps_invocations, "invocations", "fragment shader invocations for covered pixels")           \
    X(ps_helpers, "invocations", "helper invocations (uncovered pixels of shaded quads)")        \
    X(ps_warps, "warps", "fragment shader warps run")                                            \
    X(ps_discards, "pixels", "fragments the shader discarded")                                   \
    X(ps_nan_colors, "pixels", "covered fragments whose colour output had a NaN component")      \
    X(depth_pass, "pixels", "depth tests passed")                                                \
    X(depth_fail, "pixels", "depth tests failed")                                                \
    X(depth_ties, "pixels", "depth tests whose depth equalled the stored one (z-fighting)")      \
    X(samples_passed, "samples", "samples past every per-fragment test (occlusion queries)")     \
    X(stencil_pass, "pixels", "stencil tests passed")                                            \
    X(stencil_fail, "pixels", "stencil tests failed")                                            \
    X(pixels_written, "pixels", "colour writes (one a covered sample)")                          \
    X(pixels_blended, "pixels", "colour writes that blended")                                    \
    X(tex_requests, "requests", "texture instructions answered (per warp)")                      \
    X(tex_nearest_lookups, "lookups", "texture lookups filtered nearest")                        \
    X(tex_bilinear_lookups, "lookups", "texture lookups filtered bilinear")                      \
    X(tex_trilinear_lookups, "lookups", "texture lookups filtered trilinear")                    \
    X(tex_anisotropic_lookups, "lookups", "texture lookups filtered anisotropic")                \
    X(tex_nearest_texels, "texels", "texels read for nearest lookups")                           \
    X(tex_bilinear_texels, "texels", "texels read for bilinear lookups")                         \
    X(tex_trilinear_texels, "texels", "texels read for trilinear lookups")                       \
    X(tex_anisotropic_texels, "texels", "texels read for anisotropic lookups")                   \
    X(tex_anisotropic_probes, "probes", "probes taken by anisotropic lookups")                   \
    X(tex_shadow_compares, "texels", "depth comparisons of shadow lookups (one per texel read)") \
    X(tex_shadow_passes, "texels", "depth comparisons that passed (the texel does not shadow)")  \
    X(vs_alu, "instructions", "vertex shader ALU warp instructions")                             \
    X(vs_sfu, "instructions", "vertex shader transcendental warp instructions")                  \
    X(vs_texture, "instructions", "vertex shader texture warp instructions")                     \
    X(vs_branch, "instructions", "vertex shader branch warp instructions")                       \
    X(vs_memory, "instructions", "vertex shader memory warp instructions")                       \
    X(vs_lane_instructions, "instructions", "vertex shader instructions times active lanes")     \
    X(ps_alu, "instructions", "fragment shader ALU warp instructions")                           \
    X(ps_sfu, "instructions", "fragment shader transcendental warp instructions")                \
    X(ps_texture, "instructions", "fragment shader texture warp instructions")                   \
    X(ps_interp, "instructions", "fragment shader interpolation warp instructions")              \
    X(ps_branch, "instructions", "fragment shader branch warp instructions")                     \
    X(ps_memory, "instructions", "fragment shader memory warp instructions")                     \
    X(ps_lane_instructions, "instructions", "fragment shader instructions times active lanes")   \
    X(clears, "clears", "clear operations")                                                      \
    X(cleared_pixels, "pixels", "colour pixels (samples) cleared")                               \
    X(tcs_invocations, "invocations",                                                            \
      "tessellation control shader invocations (patches x output vertices)")                     \
    X(tcs_warps, "warps", "tessellation control shader warps run")                               \
    X(tcs_instructions, "instructions", "tessellation control shader warp instructions")         \
    X(ts_patches, "patches", "patches the tessellator received")                                 \
    X(ts_discarded, "patches", "patches discarded for an outer level <= 0 or NaN")               \
    X(ts_domain_points, "points", "domain points the tessellator generated")                     \
    X(ts_primitives, "primitives", "primitives the tessellator generated")                       \
    X(tes_invocations, "invocations",                                                            \
      "tessellation evaluation shader invocations (domain points)")                              \
    X(tes_warps, "warps", "tessellation evaluation shader warps run")                            \
    X(tes_instructions, "instructions", "tessellation evaluation shader warp instructions")      \
    X(gs_invocations, "invocations",                                                             \
      "geometry shader invocations (input primitives x invocations)")                            \
    X(gs_warps, "warps", "geometry shader warps run")                                            \
    X(gs_instructions, "instructions", "geometry shader warp instructions")                      \
    X(gs_vertices, "vertices", "vertices the geometry shader emitted (stream 0)")                \
    X(gs_primitives, "primitives", "primitives made of the geometry shader's strips")

struct Counters {
#define GPUSIM_COUNTER_FIELD(name, unit, desc) uint64_t name = 0;
    GPUSIM_DRAW_COUNTERS(GPUSIM_COUNTER_FIELD)
#undef GPUSIM_COUNTER_FIELD

    void add(const Counters& o) {
#define GPUSIM_COUNTER_ADD(name, unit, desc) name += o.name;
        GPUSIM_DRAW_COUNTERS(GPUSIM_COUNTER_ADD)
#undef GPUSIM_COUNTER_ADD
    }
    // Calls fn(name, unit, description, value) for every counter.
    template <typename Fn>
    void each(Fn&& fn) const {
#define GPUSIM_COUNTER_EACH(name, unit, desc) \
    fn(std::string_view(#name), std::string_view(unit), std::string_view(desc), name);
        GPUSIM_DRAW_COUNTERS(GPUSIM_COUNTER_EACH)
#undef GPUSIM_COUNTER_EACH
    }
    bool operator==(const Counters&) const = default;
};

}  // namespace gpusim::func
