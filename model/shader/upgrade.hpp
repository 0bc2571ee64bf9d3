#pragma once

// Source-level upgrade of old GLSL dialects to ones glslang emits SPIR-V for,
// in the way ANGLE translates between dialects:
//
//   GLSL ES 1.00, 3.00  ->  GLSL ES 3.10 (later ES versions stay)
//   GLSL 1.10 - 4.40    ->  GLSL 4.50 (later versions stay)
//
// It works on glslang's *preprocessed* text, so macros and #if have already
// been resolved with the original version's rules (__VERSION__ is still the
// original number) and line numbers are unchanged. The rewrite:
//   - attribute -> in, varying -> out (vertex) / in (fragment);
//   - splits global in/out declarations so each variable can carry
//     layout(location = N), for the locations the caller plans;
//   - texture2D/textureCube/texture2DProj/...Lod/...EXT -> texture/textureProj/...;
//   - gl_FragColor / gl_FragData -> declared outputs at location 0;
//     gl_FragDepthEXT -> gl_FragDepth;
//   - drops #version (re-emitted) and #extension lines for what became core;
//   - renames user identifiers that the target dialect takes for a keyword,
//     a reserved word, a type or a built-in function but the source's does
//     not (e.g. a sampler called "sample", a parameter called "sampler") to
//     _gs_<name> (glsl_words.hpp decides which).
// Nothing moves between lines; a #line directive after the inserted
// declarations keeps every original line number.

#include <map>
#include <string>
#include <vector>

#include "shader/frontend.hpp"

namespace gpusim::shader {

struct LocationPlan {
    std::map<std::string, uint32_t> inputs;    // stage input name -> location
    std::map<std::string, uint32_t> outputs;   // stage output name -> location
    std::map<std::string, uint32_t> samplers;  // sampler uniform name -> binding
};

// The uniform blocks a preprocessed source declares, in order (their block
// names, as the application spells them).
std::vector<std::string> uniform_blocks(const std::string& preprocessed);

// The sampler uniforms a preprocessed source declares, in order (application names).
std::vector<std::string> sampler_uniforms(const std::string& preprocessed, GlslVersion version);

struct Upgraded {
    std::string source;
    GlslVersion target;
    // New name -> the name the application used.
    std::map<std::string, std::string> renamed;
    // Samplers the source gives layout(binding = N), by the application's
    // name: their initial texture unit N. The binding in the upgraded source
    // is the simulator's own, one per sampler.
    std::map<std::string, uint32_t> sampler_units;
    // Uniforms of struct type declared with an initializer (not modelled:
    // the link stops).
    std::vector<std::string> initialized_uniforms;
    // Other initialized uniforms: the application's name, the name in the
    // source, and the declaration as a constant ("const vec4 c = ...;").
    struct UniformInit {
        std::string name, source_name, declaration;
    };
    std::vector<UniformInit> uniform_inits;
    // Uniforms with layout(location = N), by the application's name.
    std::map<std::string, uint32_t> uniform_locations;
    bool declared_frag_color = false;
    bool declared_frag_data = false;
};

// `label` names the shader in error messages.
Upgraded upgrade_glsl(const std::string& preprocessed, Stage stage, GlslVersion original,
                      const LocationPlan& plan, const std::string& label);

}  // namespace gpusim::shader
