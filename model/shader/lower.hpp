#pragma once

// SPIR-V -> native ISA: what a GPU driver's back end does after the front end.
// Structured control flow becomes IF/ELSE/ENDIF and LOOP/BREAK/CONT/ENDLOOP
// reconverging at the SPIR-V merge blocks; vectors, matrices and every
// GLSL.std.450 instruction become scalar instructions; phis become moves on
// the incoming edges; a linear-scan allocator assigns registers.

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "isa/isa.hpp"
#include "shader/frontend.hpp"

namespace gpusim::shader {

// SPIR-V compiled straight from an old dialect's AST, without the source
// upgrade (the differential check of the upgrade), names its inputs, outputs
// and loose uniforms instead of giving locations and block offsets; these
// supply them, from the upgraded program.
struct LowerOptions {
    const std::map<std::string, uint32_t>* input_locations = nullptr;
    const std::map<std::string, uint32_t>* output_locations = nullptr;
    bool loose_uniforms = false;
};

isa::Program lower_to_isa(const std::vector<uint32_t>& spirv, Stage stage,
                          const ProgramInterface& iface, const std::string& name,
                          const LowerOptions& options = {});

// All stages of a linked program, compiled.
struct NativeProgram {
    ProgramInterface iface;
    std::vector<isa::Program> stages;
    const isa::Program* stage(Stage s) const;
};

NativeProgram compile_native(const LinkedProgram& linked, const std::string& name);

}  // namespace gpusim::shader
