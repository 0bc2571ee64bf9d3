#pragma once

// Which of a shader's identifiers the source upgrade (upgrade.hpp) must
// rename: those legal in the dialect of the source but taken in the dialect
// the upgraded text is compiled in (GLSL 4.50 or GLSL ES 3.10 under
// GL_KHR_vulkan_glsl, glslang's rules for SPIR-V), as a keyword, a reserved
// word, a type, or a built-in function.
//
// Keywords, reserved words and types are decided by glslang itself, which
// compiles both dialects: a word is tried as a variable's name at each
// version, with the extensions the source enables (an extension can make a
// word a keyword: "patch" with GL_ARB_tessellation_shader), cached per
// process. Built-in functions, which a variable or function of the shader's
// own may hide, come from a table of the versions that introduced each one
// (GLSL 4.60 and GLSL ES 3.20 §8, "Built-in Functions"); only a name the
// source declares is moved, since one it only calls is the built-in (an
// extension may provide it before its version does: floatBitsToInt with
// GL_ARB_shader_bit_encoding at 1.50).

#include <string>
#include <vector>

#include "shader/frontend.hpp"

namespace gpusim::shader {

struct SourceDialect {
    GlslVersion version;
    std::vector<std::string> extensions;  // those #extension enables, requires or warns of
};

// `declared`: the source declares `word` (a variable, parameter or function).
bool must_rename(const std::string& word, const SourceDialect& source, GlslVersion target,
                 bool declared);

// Whether glslang takes `word` for a variable's name at version `v` with
// these extensions enabled, under the OpenGL rules or (vulkan) the rules
// the upgraded text is compiled with.
bool takes_as_name(const std::string& word, GlslVersion v, bool vulkan,
                   const std::vector<std::string>& extensions);

}  // namespace gpusim::shader
