#pragma once

// Fixed-function vertex and fragment processing, generated as shaders, in
// the spirit of Mesa's ffvertex_prog and its texture-environment program:
// the state that selects what a stage computes (which lights, texture
// environments, fog mode, ...) is a key, and the key gives the GLSL source
// of a program that computes it with the compatibility built-ins
// (compat_builtins.hpp). Values that only parameterize the computation
// (matrices, light colours, the fog colour) stay uniforms. The driver links
// one program per key (and application program, where one has only some
// stages) and caches it.

#include <array>
#include <cstdint>
#include <string>

#include "shader/compat_builtins.hpp"

namespace gpusim::driver {

struct FfTexEnv {
    uint32_t mode = 0x2100;  // GL_MODULATE
    // GL_COMBINE (GL 2.1 §3.8.13): functions, sources and operands of RGB
    // and alpha, and the scales.
    uint32_t combine_rgb = 0x2100, combine_alpha = 0x2100;
    std::array<uint32_t, 3> src_rgb{0x1702, 0x8578, 0x8576};    // TEXTURE, PREVIOUS, CONSTANT
    std::array<uint32_t, 3> src_alpha{0x1702, 0x8578, 0x8576};  // TEXTURE, PREVIOUS, CONSTANT
    std::array<uint32_t, 3> op_rgb{0x0300, 0x0300, 0x0302};     // SRC_COLOR, SRC_COLOR, SRC_ALPHA
    std::array<uint32_t, 3> op_alpha{0x0302, 0x0302, 0x0302};   // SRC_ALPHA
    float rgb_scale = 1.0f, alpha_scale = 1.0f;
};

struct FfKey {
    bool vertex = false, fragment = false;  // which stages to generate
    // Vertex processing.
    bool lighting = false, two_side = false, local_viewer = false, separate_specular = false;
    bool normalize = false, rescale_normal = false;
    uint8_t lights = 0;                // GL_LIGHTi enabled
    uint8_t local_lights = 0;          // position w != 0
    uint8_t spot_lights = 0;           // spot cutoff != 180
    uint32_t color_material = 0;       // 0, or GL_AMBIENT_AND_DIFFUSE, GL_DIFFUSE, ...
    uint32_t color_material_face = 0;  // GL_FRONT, GL_BACK, GL_FRONT_AND_BACK
    // Texture coordinate generation, per unit and coordinate (s, t, r, q):
    // 0 off, else GL_OBJECT_LINEAR, GL_EYE_LINEAR, GL_SPHERE_MAP, ...
    std::array<std::array<uint32_t, 4>, shader::kCompatTextureCoords> texgen{};
    bool point_size = false;  // GL_POINT_DISTANCE_ATTENUATION differs from (1, 0, 0)
    // Fog (GL 2.1 §3.10).
    uint32_t fog = 0;               // 0, or GL_LINEAR, GL_EXP, GL_EXP2
    bool fog_coord_attrib = false;  // GL_FOG_COORD_SRC is GL_FOG_COORD
    // Fragment processing: per texture unit, the enabled target's sampler
    // type (0: none), the texture's base format class and its environment.
    std::array<uint32_t, shader::kCompatTextureUnits> tex_target{};  // GL_TEXTURE_2D, ...
    std::array<uint32_t, shader::kCompatTextureUnits> tex_base{};  // GL_RGBA, GL_RGB, GL_ALPHA, ...
    std::array<FfTexEnv, shader::kCompatTextureUnits> env{};
    uint8_t coord_replace = 0;     // units whose coordinates are gl_PointCoord (point sprites)
    bool color_sum = false;        // GL_COLOR_SUM, or separate specular with lighting
    bool flat = false;             // glShadeModel(GL_FLAT)
    uint32_t alpha_func = 0x0207;  // GL_ALWAYS: no test
    // The fragments of a pixel rectangle (GL 2.1 §3.6.4, §3.7), made by
    // drawing a rectangle: each takes its group of the image bound to
    // kFfPixels, selected by its window position, as its colour
    // (FfPixels::Color), its depth (Depth), or as a bit that keeps it or
    // discards it (Bitmap).
    enum class Pixels : uint8_t { None, Color, Depth, Bitmap } pixels = Pixels::None;

    std::string text() const;  // the key, as the cache keys it
};

// The generated sources (GLSL 1.30 with compatibility built-ins). `user_fs`
// / `user_vs`: the other stage is the application's, which reads or writes
// the built-in varyings; otherwise the two generated stages share their own.
std::string ff_vertex_shader(const FfKey& k, bool user_fs);
std::string ff_fragment_shader(const FfKey& k, bool user_vs);

// The sampler uniform of texture unit `unit` in a generated fragment
// shader, and the alpha test's reference uniform.
std::string ff_sampler_name(uint32_t unit);
inline constexpr const char* kFfAlphaRef = "gs_ff_alpha_ref";
// A pixel rectangle's image, and its placement: the window position of
// group (0, 0)'s corner and the zoom (xy, zw), and the image's size.
inline constexpr const char* kFfPixels = "gs_ff_pixels";
inline constexpr const char* kFfPixelRect = "gs_ff_pixel_rect";
inline constexpr const char* kFfPixelSize = "gs_ff_pixel_size";
inline constexpr const char* kFfEnvScale = "gs_ff_scale";

}  // namespace gpusim::driver
