#pragma once

// The compatibility profile's built-in variables (GLSL 1.20 §7.3 - §7.6,
// GLSL 4.60 §7.1.1 and §7.4.1's "compatibility profile" lists), lowered the
// way Mesa's ir_builtin_variables and state tracker lower them: each becomes
// an ordinary declared variable with a name the simulator reserves (_gs_...),
// so the target dialect, which has none of them, compiles it.
//
//   - vertex attributes (gl_Vertex, gl_Color, gl_MultiTexCoordN, ...) become
//     vertex inputs, placed like the application's own; the driver feeds each
//     from its legacy array or current value (compat_attribute below);
//   - state (gl_ModelViewProjectionMatrix, gl_LightSource[], gl_Fog, ...)
//     becomes default-block uniforms, which the driver writes at each draw
//     from the GL state they mirror;
//   - the colour, texture coordinate and fog varyings become outputs of the
//     vertex stage and inputs of the fragment stage with matching names:
//     gl_FrontColor is read as gl_Color (gl_BackColor on back faces when
//     GL_VERTEX_PROGRAM_TWO_SIDE is on), each vertex colour clamped to [0, 1]
//     (GL_CLAMP_VERTEX_COLOR's initial TRUE);
//   - gl_ClipVertex becomes a private variable whose distances to the user
//     clip planes (gl_ClipPlane[], eye space) are the clip distances;
//   - ftransform() is gl_ModelViewProjectionMatrix * gl_Vertex, so a
//     generated fixed-function vertex program that calls it is invariant
//     with a user shader that does.

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "shader/frontend.hpp"

namespace gpusim::shader {

// gl_MaxLights, gl_MaxClipPlanes, gl_MaxTextureUnits, gl_MaxTextureCoords:
// what Mesa gives (llvmpipe included).
inline constexpr uint32_t kCompatLights = 8, kCompatClipPlanes = 8, kCompatTextureUnits = 8,
                          kCompatTextureCoords = 8;

// The legacy vertex arrays and current attributes (GL 2.1 §2.7, §2.8), in
// the order the driver keeps them.
enum class CompatAttrib : uint32_t {
    Vertex,
    Normal,
    Color,
    SecondaryColor,
    FogCoord,
    TexCoord0,  // ... TexCoord0 + 7
    Count = TexCoord0 + kCompatTextureCoords,
};

// The uniform that carries GL_DEPTH_TEXTURE_MODE for the sampler uniform
// the application calls `sampler`, and back.
std::string depth_mode_uniform(const std::string& sampler);
std::optional<std::string> depth_mode_sampler(std::string_view uniform);

// The compatibility attribute an input of that name (in the upgraded
// source) is, if it is one.
std::optional<CompatAttrib> compat_attribute(std::string_view input_name);
std::string compat_attribute_input(CompatAttrib a);  // "_gs_Vertex", "_gs_MultiTexCoord3"

// How the upgrade rewrites the compatibility names a source uses.
struct CompatUse {
    // Declarations the upgraded source needs before its own text (struct
    // types, uniforms, the fragment stage's colour selection).
    std::string header;
    // Inputs and outputs to declare as if the source had (type, name incl.
    // any array suffix): they take planned locations like the source's own.
    struct Io {
        std::string type, name, suffix;
        std::string interpolation;  // "flat", "noperspective", ... or empty
    };
    std::vector<Io> inputs, outputs;
    // Vertex stage: the source's main() is renamed and this main() calls it
    // and then does what the fixed-function stage after it would (clamp the
    // colours, compute clip distances). Empty when nothing is needed.
    std::string epilogue;
    bool rename_main = false;
    // Geometry stage: the same, before each EmitVertex() (which the source
    // calls as _gs_EmitVertex()).
    bool emit_hook = false;
};

// Rewrites token text in place: `name` is the identifier; returns the
// replacement text (which may be an expression), or nullopt when the name
// is no compatibility built-in. `use` gathers what the rewrite needs.
class CompatRewriter {
  public:
    explicit CompatRewriter(Stage stage) : stage_(stage) {}
    std::optional<std::string> rewrite(const std::string& name);
    // Called once the whole source is scanned. `declared`: names the source
    // declares itself (a redeclared gl_TexCoord[] keeps its own size);
    // `writes_clip_distance`: the source writes gl_ClipDistance.
    CompatUse finish(const std::vector<std::string>& declared, bool writes_clip_distance) const;
    // A fragment shader's redeclaration of gl_Color or gl_SecondaryColor
    // with an interpolation qualifier (GLSL 1.30 §4.3.7): the qualifier of
    // the inputs it reads.
    void redeclare(const std::string& name, const std::string& interpolation);
    // A call of shadow1D, shadow2D, ... (GLSL 1.20 §8.7), which return the
    // comparison as a vec4 that GL_DEPTH_TEXTURE_MODE arranges: the helper
    // it is rewritten to (returned), taking the mode from the uniform
    // `mode_uniform` (empty: GL_LUMINANCE, the initial mode).
    std::string shadow_call(const std::string& fn, const std::string& mode_uniform);
    // A geometry or tessellation stage's gl_in[i].gl_<member> (`output`: a
    // control stage's gl_out[i].gl_<member>), member "FrontColor",
    // "TexCoord", "ClipVertex", ...: the per-vertex array that stands for it
    // ("_gs_in_FrontColor", "_gs_out_ClipVertex"), declared by finish().
    std::string per_vertex(bool output, const std::string& member);

  private:
    Stage stage_;
    std::vector<std::string> used_;                     // the _gs_ names, in first-use order
    std::map<std::string, std::string> interpolation_;  // _gs_ input -> qualifier
    std::vector<std::string> shadow_fns_, mode_uniforms_;
    std::vector<std::pair<bool, std::string>> per_vertex_;  // (output, member)
    void use(const std::string& n);
    bool uses(const std::string& n) const;
};

}  // namespace gpusim::shader
