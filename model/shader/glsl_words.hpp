#pragma once

// Which of a shader's identifiers the source upgrade (upgrade.hpp) must
// rename: those legal in the dialect of the source but taken in the dialect
// the upgraded text is compiled in (GLSL 4.50 or GLSL ES 3.10 under
// GL_KHR_vulkan_glsl, glslang's rules for SPIR-V), as a keyword, a reserved
// word, a type, or a built-in function.
//
// Keywords, reserved words and types are decided by glslang itself, which
// compiles both dialects: a word is tried as a variable's name at each
// version (cached per process). Built-in functions, which may be shadowed by
// a variable but not redefined, come from a table of the versions that
// introduced each one (GLSL 4.60 and GLSL ES 3.20 §8, "Built-in Functions").

#include <string>

#include "shader/frontend.hpp"

namespace gpusim::shader {

bool must_rename(const std::string& word, GlslVersion source, GlslVersion target);

// Whether glslang takes `word` for a variable's name at version `v`, under
// the OpenGL rules or (vulkan) the rules the upgraded text is compiled with.
bool takes_as_name(const std::string& word, GlslVersion v, bool vulkan);

}  // namespace gpusim::shader
