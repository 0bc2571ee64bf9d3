#pragma once

// The shader front end: what a GL driver does at glLinkProgram.
//
//   GLSL (any dialect) --glslang preprocess--> upgrade to ES 3.10 / GLSL 4.50
//   --glslang, Vulkan relaxed rules--> AST --link, IO mapping, reflection-->
//   interface --GlslangToSpv--> SPIR-V --SPIRV-Tools optimizer--> SPIR-V
//
// Loose uniforms of every stage end up in one default uniform block with a
// std140 layout that is identical in all stages; samplers are opaque and get
// binding slots. The interface says where each uniform lives, so the driver
// can fill the block from glUniform* calls.

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace gpusim::shader {

// The name of the uniform block that holds a program's loose uniforms.
inline constexpr const char* kDefaultUniformBlock = "gpusim_Default";

enum class Stage : uint8_t { Vertex, TessControl, TessEval, Geometry, Fragment, Compute };
const char* stage_name(Stage s);
inline constexpr int kNumStages = 6;

// What a source with no #version line means: GLSL ES 1.00 in an ES context,
// GLSL 1.10 in a desktop one.
enum class Dialect : uint8_t { ES, Desktop };

struct ShaderSource {
    Stage stage = Stage::Vertex;
    std::string source;
    std::string label;  // how messages name it, e.g. "shader 3"
};

struct GlslVersion {
    int number = 100;
    bool es = true;
    bool operator==(const GlslVersion&) const = default;
};

// One active uniform as the application sees it. Arrays of basic types are a
// single entry whose elements take consecutive locations; arrays of structs
// are listed member by member ("lights[1].pos").
struct Uniform {
    std::string name;            // as glGetUniformLocation spells it, without a trailing [0]
    uint32_t gl_type = 0;        // GL_FLOAT_VEC4, GL_SAMPLER_2D, ...
    uint32_t array_size = 1;     // 1 for a non-array
    uint32_t location = 0;       // first element's location
    int32_t offset = -1;         // byte offset in the default block; -1 for samplers
    uint32_t array_stride = 0;   // bytes between elements
    uint32_t matrix_stride = 0;  // bytes between matrix columns
    int32_t sampler_slot = -1;   // first element's sampler slot; -1 for non-samplers
    // A sampler's first element's texture unit before any glUniform1i: 0, or
    // N from layout(binding = N) (GLSL 4.60 §4.4.6; elements take N, N+1, ...).
    uint32_t initial_unit = 0;
    // layout(location = N) (GLSL 4.60 §4.4.3): the location the application
    // may use without asking glGetUniformLocation; -1 without one.
    int32_t explicit_location = -1;
    bool is_sampler() const { return sampler_slot >= 0; }
    bool operator==(const Uniform&) const = default;
};

struct Attribute {
    std::string name;
    uint32_t gl_type = 0;
    uint32_t location = 0;
    uint32_t slots = 1;  // locations it takes (a mat4 takes 4)
    bool operator==(const Attribute&) const = default;
};

// A named uniform block (std140 or shared, both laid out as std140): the
// application binds a buffer range to it. Its index here is what
// glGetUniformBlockIndex answers for its name.
struct UniformBlock {
    std::string name;      // the block's name ("Scene"), as glGetUniformBlockIndex spells it
    uint32_t binding = 0;  // its SPIR-V Binding decoration
    uint32_t size = 0;     // bytes
    // The binding point it starts at: the source's layout(binding = N), else 0.
    uint32_t initial_binding = 0;
    bool operator==(const UniformBlock&) const = default;
};

// A fragment shader output (a colour target's), with the location it writes.
struct FragmentOutput {
    std::string name;
    uint32_t location = 0;
    bool operator==(const FragmentOutput&) const = default;
};

struct ProgramInterface {
    std::vector<Uniform> uniforms;
    std::vector<UniformBlock> blocks;
    std::vector<Attribute> attributes;
    std::vector<FragmentOutput> outputs;  // the fragment stage's user outputs
    uint32_t default_block_size = 0;
    // The default block's contents at link time: uniform initializers
    // (GLSL 4.60 §4.3.5), zeros elsewhere; empty when there are none.
    std::vector<uint8_t> default_block_initial;
    uint32_t num_sampler_slots = 0;
    // SPIR-V Binding decoration of each sampler variable -> its first slot.
    std::map<uint32_t, uint32_t> sampler_binding_slot;

    // Our location for a name the application asked about: "m", "a[3]",
    // "a[0]", "a", "s[1].f". nullopt for inactive or unknown names.
    std::optional<uint32_t> uniform_location(std::string_view name) const;
    // The uniform whose elements cover `location`, and which element it is.
    const Uniform* uniform_at(uint32_t location, uint32_t* element) const;
    std::optional<uint32_t> attribute_location(std::string_view name) const;
    std::optional<uint32_t> block_index(std::string_view name) const;
    uint32_t num_uniform_locations() const;
    bool operator==(const ProgramInterface&) const = default;
};

struct CompiledStage {
    Stage stage = Stage::Vertex;
    GlslVersion original_version;
    std::string upgraded_source;  // what glslang compiled (== source when no upgrade was needed)
    std::vector<uint32_t> spirv;  // optimized
    bool operator==(const CompiledStage&) const = default;
};

struct LinkedProgram {
    ProgramInterface iface;
    std::vector<CompiledStage> stages;
    const CompiledStage* stage(Stage s) const;
    bool operator==(const LinkedProgram&) const = default;
};

// Compiles and links. A compile or link error is an Error whose message gives
// the shader's label, its own line numbers and glslang's message.
// `attrib_bindings` are glBindAttribLocation's name -> location.
LinkedProgram link_program(const std::vector<ShaderSource>& shaders,
                           const std::map<std::string, uint32_t>& attrib_bindings, Dialect dialect);
// What a link's result depends on, as one string: the dialect, each shader's
// stage and source, and the bindings (not the labels, which only name
// shaders in errors). link_program keeps its results under it, in the
// process and in the disk cache (program_cache.hpp) as "link" + key.
std::string program_key(const std::vector<ShaderSource>& shaders,
                        const std::map<std::string, uint32_t>& attrib_bindings, Dialect dialect);

// SPIR-V straight from the shader's own dialect, with no source upgrade:
// glslang builds an AST for GLSL ES 1.00 too and can translate it, though
// the result does not follow Vulkan's rules (loose uniforms, unlocated
// varyings). Only the upgrade's differential test uses it.
std::vector<uint32_t> compile_without_upgrade(const ShaderSource& shader, Dialect dialect);

// Compiles one shader alone (glCompileShader's check); errors as above.
void check_compiles(const ShaderSource& shader, Dialect dialect);

// The version a source declares, or the dialect's default.
GlslVersion detect_version(std::string_view source, Dialect dialect);

// Number of uniform locations / attribute slots a GL type takes per element.
uint32_t gl_type_columns(uint32_t gl_type);
uint32_t gl_type_components(uint32_t gl_type);  // per column
bool gl_type_is_sampler(uint32_t gl_type);
// The texture target a sampler of this type reads (0: not a sampler).
uint32_t sampler_target(uint32_t gl_type);
const char* gl_type_name(uint32_t gl_type);

}  // namespace gpusim::shader
