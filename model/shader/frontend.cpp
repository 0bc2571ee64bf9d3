#include "shader/frontend.hpp"

#include <GLES3/gl32.h>
#include <glslang/Include/Types.h>
#include <glslang/MachineIndependent/localintermediate.h>
#include <glslang/Public/ResourceLimits.h>
#include <glslang/Public/ShaderLang.h>
#include <glslang/SPIRV/GlslangToSpv.h>
#include <spirv-tools/optimizer.hpp>

#include <algorithm>
#include <bit>
#include <cstring>
#include <map>
#include <memory>
#include <mutex>
#include <regex>
#include <set>
#include <sstream>
#include <tuple>

#include "common/error.hpp"
#include "gcs/registers.hpp"
#include "shader/program_cache.hpp"
#include "shader/upgrade.hpp"

namespace gpusim::shader {

const char* stage_name(Stage s) {
    switch (s) {
        case Stage::Vertex:
            return "vertex";
        case Stage::TessControl:
            return "tessellation control";
        case Stage::TessEval:
            return "tessellation evaluation";
        case Stage::Geometry:
            return "geometry";
        case Stage::Fragment:
            return "fragment";
        case Stage::Compute:
            return "compute";
    }
    return "?";
}

namespace {

EShLanguage language(Stage s) {
    switch (s) {
        case Stage::Vertex:
            return EShLangVertex;
        case Stage::TessControl:
            return EShLangTessControl;
        case Stage::TessEval:
            return EShLangTessEvaluation;
        case Stage::Geometry:
            return EShLangGeometry;
        case Stage::Fragment:
            return EShLangFragment;
        case Stage::Compute:
            return EShLangCompute;
    }
    return EShLangVertex;
}

void init_glslang() {
    static std::once_flag once;
    std::call_once(once, [] { glslang::InitializeProcess(); });
}

// The source's line `n` (1-based), for quoting in messages.
std::string source_line(const std::string& src, int n) {
    std::istringstream in(src);
    std::string line;
    for (int i = 1; std::getline(in, line); ++i) {
        if (i == n) return line;
    }
    return "";
}

// Rewrites glslang's "ERROR: 0:12: 'x' : undeclared identifier" lines as
// "LABEL (vertex shader) line 12: 'x' : undeclared identifier", quoting the line.
std::string format_log(const std::string& label, Stage stage, const std::string& log,
                       const std::string& original) {
    std::istringstream in(log);
    std::string line, out;
    while (std::getline(in, line)) {
        if (line.empty()) continue;
        std::string kind;
        for (const char* k : {"ERROR: ", "WARNING: "}) {
            if (line.rfind(k, 0) == 0) {
                kind = k;
                break;
            }
        }
        if (kind.empty()) continue;
        std::string rest = line.substr(kind.size());
        // "0:12: message"
        int line_no = -1;
        size_t c1 = rest.find(':');
        if (c1 != std::string::npos) {
            size_t c2 = rest.find(':', c1 + 1);
            if (c2 != std::string::npos) {
                try {
                    line_no = std::stoi(rest.substr(c1 + 1, c2 - c1 - 1));
                    rest = rest.substr(c2 + 1);
                } catch (...) {
                    line_no = -1;
                }
            }
        }
        while (!rest.empty() && rest.front() == ' ') rest.erase(0, 1);
        if (rest.rfind("compilation terminated", 0) == 0 ||
            rest.find("compilation errors") != std::string::npos)
            continue;
        std::string where = line_no > 0 ? fmt::format(" line {}", line_no) : "";
        out += fmt::format("{} ({} shader){}: {}{}\n", label, stage_name(stage), where,
                           kind == "WARNING: " ? "warning: " : "", rest);
        if (line_no > 0) {
            std::string src = source_line(original, line_no);
            if (!src.empty()) out += fmt::format("    {} | {}\n", line_no, src);
        }
    }
    if (out.empty()) out = log;
    return out;
}

// Extensions whose features are core in the upgrade's target (GLSL 4.50,
// GLSL ES 3.20) and that a source may name at an earlier version.
const std::set<std::string>& core_in_target() {
    static const std::set<std::string> s = {
        "GL_ARB_arrays_of_arrays",
        "GL_ARB_conservative_depth",
        "GL_ARB_cull_distance",
        "GL_ARB_derivative_control",
        "GL_ARB_enhanced_layouts",
        "GL_ARB_explicit_attrib_location",
        "GL_ARB_explicit_uniform_location",
        "GL_ARB_fragment_coord_conventions",
        "GL_ARB_fragment_layer_viewport",
        "GL_ARB_gpu_shader5",
        "GL_ARB_sample_shading",
        "GL_ARB_separate_shader_objects",
        "GL_ARB_shader_bit_encoding",
        "GL_ARB_shader_texture_image_samples",
        "GL_ARB_shading_language_420pack",
        "GL_ARB_shading_language_packing",
        "GL_ARB_tessellation_shader",
        "GL_ARB_texture_cube_map_array",
        "GL_ARB_texture_gather",
        "GL_ARB_texture_multisample",
        "GL_ARB_texture_query_levels",
        "GL_ARB_texture_query_lod",
        "GL_ARB_uniform_buffer_object",
        "GL_ARB_viewport_array",
        "GL_OES_sample_variables",
        "GL_OES_shader_multisample_interpolation",
        "GL_OES_geometry_shader",
        "GL_EXT_geometry_shader",
        "GL_OES_tessellation_shader",
        "GL_EXT_tessellation_shader",
        "GL_OES_texture_cube_map_array",
        "GL_EXT_texture_cube_map_array",
        "GL_OES_shader_io_blocks",
        "GL_EXT_shader_io_blocks",
        "GL_OES_gpu_shader5",
        "GL_EXT_gpu_shader5",
    };
    return s;
}

// Whether glslang's preprocessor accepts `#extension name : require` at `v`.
bool glslang_knows(const std::string& name, GlslVersion v, EShLanguage lang) {
    static std::mutex mutex;
    static std::map<std::tuple<std::string, int, bool, int>, bool> known;
    const auto key = std::make_tuple(name, v.number, v.es, int(lang));
    std::lock_guard<std::mutex> lock(mutex);
    if (auto it = known.find(key); it != known.end()) return it->second;
    const std::string text = fmt::format("#version {}{}\n#extension {} : require\n", v.number,
                                         v.es && v.number >= 300 ? " es" : "", name);
    glslang::TShader s(lang);
    const char* str = text.c_str();
    s.setStrings(&str, 1);
    std::string out;
    glslang::TShader::ForbidIncluder includer;
    const EProfile profile = v.es ? EEsProfile : (v.number >= 150 ? ECoreProfile : ENoProfile);
    const bool ok = s.preprocess(GetDefaultResources(), v.number, profile, false, false,
                                 EShMsgDefault, &out, includer);
    return known[key] = ok;
}

// The source as Mesa's preprocessor reads it, for glslang's: a backslash
// before a newline joins the lines at every version (glcpp does; glslang only
// from GLSL 4.20 and ES 3.00, whose §3.2 introduced it), and an #extension
// line requiring an extension that is core in the target but unknown to
// glslang at the source's version only enables it (glslang warns of an
// unknown extension enabled, and fails one required; the upgraded text is
// compiled where the extension's features are core). Every line keeps its
// number: the joined lines' newlines follow the joined line.
std::string mesa_source(const std::string& src, GlslVersion v, EShLanguage lang) {
    std::string out;
    out.reserve(src.size());
    int owed = 0;
    for (size_t i = 0; i < src.size(); ++i) {
        if (src[i] == '\\' &&
            (src.compare(i + 1, 1, "\n") == 0 || src.compare(i + 1, 2, "\r\n") == 0)) {
            i += src[i + 1] == '\r' ? 2 : 1;
            ++owed;
            continue;
        }
        out += src[i];
        if (src[i] == '\n') {
            out.append(size_t(owed), '\n');
            owed = 0;
        }
    }
    out.append(size_t(owed), '\n');
    // #extension lines.
    std::string res;
    size_t pos = 0;
    while (pos < out.size()) {
        size_t end = out.find('\n', pos);
        if (end == std::string::npos) end = out.size();
        std::string line = out.substr(pos, end - pos);
        static const std::regex ext(R"(^\s*#\s*extension\s+(\w+)\s*:\s*(\w+)\s*$)");
        std::smatch m;
        if (std::regex_match(line, m, ext) && core_in_target().count(m[1].str()) &&
            m[2] != "disable" && !glslang_knows(m[1].str(), v, lang))
            line = "#extension " + m[1].str() + " : enable";
        res += line;
        if (end < out.size()) res += '\n';
        pos = end + 1;
    }
    return res;
}

std::string preprocess(const ShaderSource& sh, GlslVersion v) {
    glslang::TShader s(language(sh.stage));
    const std::string source = mesa_source(sh.source, v, language(sh.stage));
    const char* text = source.c_str();
    s.setStrings(&text, 1);
    std::string out;
    glslang::TShader::ForbidIncluder includer;
    const EProfile profile = v.es ? EEsProfile : (v.number >= 150 ? ECoreProfile : ENoProfile);
    if (!s.preprocess(GetDefaultResources(), v.number, profile, false, false, EShMsgDefault, &out,
                      includer)) {
        fail("{}", format_log(sh.label, sh.stage, s.getInfoLog(), sh.source));
    }
    return out;
}

std::unique_ptr<glslang::TShader> parse_upgraded(const std::string& text, const ShaderSource& sh) {
    auto s = std::make_unique<glslang::TShader>(language(sh.stage));
    const char* str = text.c_str();
    s->setStrings(&str, 1);
    s->setEnvInput(glslang::EShSourceGlsl, language(sh.stage), glslang::EShClientVulkan, 100);
    s->setEnvInputVulkanRulesRelaxed();
    s->setEnvClient(glslang::EShClientVulkan, glslang::EShTargetVulkan_1_0);
    s->setEnvTarget(glslang::EShTargetSpv, glslang::EShTargetSpv_1_0);
    s->setGlobalUniformBlockName(kDefaultUniformBlock);
    s->setGlobalUniformSet(0);
    s->setGlobalUniformBinding(0);
    s->setAutoMapBindings(true);
    s->setAutoMapLocations(true);
    const auto msgs = static_cast<EShMessages>(EShMsgSpvRules | EShMsgVulkanRules);
    if (!s->parse(GetDefaultResources(), 100, false, msgs)) {
        fail("{}", format_log(sh.label, sh.stage, s->getInfoLog(), sh.source));
    }
    return s;
}

constexpr auto kLinkMessages = static_cast<EShMessages>(EShMsgSpvRules | EShMsgVulkanRules);

// Undo the upgrade's renames in a reflected name ("s._gs_sample" -> "s.sample").
std::string app_name(std::string name, const std::map<std::string, std::string>& renamed) {
    if (name.find("_gs_") == std::string::npos) return name;
    for (const auto& [neu, old] : renamed) {
        size_t pos = 0;
        while ((pos = name.find(neu, pos)) != std::string::npos) {
            bool left = pos == 0 || !(std::isalnum(static_cast<unsigned char>(name[pos - 1])) ||
                                      name[pos - 1] == '_');
            size_t end = pos + neu.size();
            bool right = end == name.size() ||
                         !(std::isalnum(static_cast<unsigned char>(name[end])) || name[end] == '_');
            if (left && right) {
                name.replace(pos, neu.size(), old);
                pos += old.size();
            } else {
                pos = end;
            }
        }
    }
    return name;
}

struct StageWork {
    const ShaderSource* src;
    GlslVersion version;
    std::string preprocessed;
    Upgraded upgraded;
    std::unique_ptr<glslang::TShader> shader;
};

// The application's name of a stage input or output: an interface block's
// block name, else the variable's (as the application spelled it).
std::string io_name(glslang::TIntermSymbol* sym,
                    const std::map<std::string, std::string>& renamed) {
    const std::string name = sym->getType().getBasicType() == glslang::EbtBlock
                                 ? std::string(sym->getType().getTypeName().c_str())
                                 : std::string(sym->getName().c_str());
    return app_name(name, renamed);
}

// Calls fn(symbol) for each variable in a tree's linker objects (every
// global the stage declares).
template <typename Fn>
void for_each_declared(glslang::TIntermediate* in, Fn&& fn) {
    glslang::TIntermAggregate* root =
        in && in->getTreeRoot() ? in->getTreeRoot()->getAsAggregate() : nullptr;
    if (!root) return;
    for (TIntermNode* n : root->getSequence()) {
        glslang::TIntermAggregate* objs = n->getAsAggregate();
        if (!objs || objs->getOp() != glslang::EOpLinkerObjects) continue;
        for (TIntermNode* o : objs->getSequence())
            if (glslang::TIntermSymbol* sym = o->getAsSymbolNode()) fn(sym);
    }
}

// The samplers of a uniform whose type holds structs (struct S { sampler2D
// t[4]; } s[2]), flattened in declaration order, as reflection names them
// ("s[0].t", "s[1].t"), each with its element count. Every one takes its
// slots, used or not, so that an index into the aggregate is a slot offset.
void sampler_leaves(const glslang::TType& type, const std::string& name,
                    std::vector<std::pair<std::string, uint32_t>>& out) {
    if (type.isArray() && (type.isStruct() || type.getArraySizes()->getNumDims() > 1 ||
                           type.getBasicType() != glslang::EbtSampler)) {
        const glslang::TType elem(type, 0);
        for (int i = 0; i < type.getOuterArraySize(); ++i)
            sampler_leaves(elem, name + "[" + std::to_string(i) + "]", out);
        return;
    }
    if (type.isStruct()) {
        for (const glslang::TTypeLoc& m : *type.getStruct())
            sampler_leaves(*m.type, name + "." + m.type->getFieldName().c_str(), out);
        return;
    }
    if (type.getBasicType() == glslang::EbtSampler)
        out.emplace_back(name, type.isArray() ? uint32_t(type.getOuterArraySize()) : 1u);
}

// Structs (not blocks) or arrays of arrays: reflected piece by piece.
bool reflected_in_pieces(const glslang::TType& type) {
    return (type.isStruct() && type.getBasicType() != glslang::EbtBlock) ||
           (type.isArray() && type.getArraySizes()->getNumDims() > 1);
}

// Locations of a single stage's outputs, as glslang's IO mapper assigned
// them: the next stage's inputs get the same ones by name. Reflection does
// not list the outputs of a stage other than the last, so this reads the
// linker objects of the mapped tree.
struct StageOutputs {
    std::map<std::string, uint32_t> locations;
    uint32_t end = 0;  // the first location past them all
};
StageOutputs output_locations(std::vector<StageWork>& units) {
    glslang::TProgram p;
    for (StageWork& w : units) p.addShader(w.shader.get());
    const StageWork& w = units.front();
    if (!p.link(kLinkMessages) || !p.mapIO()) {
        fail("{}", format_log(w.src->label, w.src->stage, p.getInfoLog(), w.src->source));
    }
    std::map<std::string, std::string> renamed;
    for (const StageWork& u : units)
        renamed.insert(u.upgraded.renamed.begin(), u.upgraded.renamed.end());
    StageOutputs res;
    const EShLanguage lang = language(w.src->stage);
    for_each_declared(p.getIntermediate(lang), [&](glslang::TIntermSymbol* sym) {
        const glslang::TQualifier& q = sym->getQualifier();
        if (q.storage != glslang::EvqVaryingOut || q.builtIn != glslang::EbvNone ||
            !q.hasLocation())
            return;
        res.locations[io_name(sym, renamed)] = q.layoutLocation;
        res.end = std::max<uint32_t>(
            res.end, q.layoutLocation + uint32_t(glslang::TIntermediate::computeTypeLocationSize(
                                            sym->getType(), lang)));
    });
    return res;
}

// A user-declared stage input (gl_in and the other built-in blocks aside).
bool user_input(glslang::TIntermSymbol* sym) {
    const glslang::TQualifier& q = sym->getQualifier();
    if (q.storage != glslang::EvqVaryingIn || q.builtIn != glslang::EbvNone) return false;
    const bool block = sym->getType().getBasicType() == glslang::EbtBlock;
    return std::string_view(block ? sym->getType().getTypeName().c_str() : sym->getName().c_str())
               .substr(0, 3) != "gl_";
}

// A stage's user-declared inputs and the locations each takes.
std::vector<std::pair<std::string, uint32_t>> declared_inputs(StageWork& w) {
    std::vector<std::pair<std::string, uint32_t>> out;
    for_each_declared(w.shader->getIntermediate(), [&](glslang::TIntermSymbol* sym) {
        if (!user_input(sym)) return;
        out.emplace_back(io_name(sym, w.upgraded.renamed),
                         uint32_t(glslang::TIntermediate::computeTypeLocationSize(
                             sym->getType(), language(w.src->stage))));
    });
    return out;
}

// The user-declared inputs a stage statically uses: read anywhere in its
// code, whether or not that code runs (GLSL ES 3.00 §3.9.1's "static use").
std::set<std::string> used_inputs(StageWork& w) {
    struct Finder : glslang::TIntermTraverser {
        const std::map<std::string, std::string>* renamed;
        std::set<std::string> used;
        void visitSymbol(glslang::TIntermSymbol* sym) override {
            if (user_input(sym)) used.insert(io_name(sym, *renamed));
        }
    } finder;
    finder.renamed = &w.upgraded.renamed;
    glslang::TIntermediate* in = w.shader->getIntermediate();
    glslang::TIntermAggregate* root =
        in && in->getTreeRoot() ? in->getTreeRoot()->getAsAggregate() : nullptr;
    if (!root) return {};
    for (TIntermNode* n : root->getSequence()) {
        glslang::TIntermAggregate* a = n->getAsAggregate();
        if (a && a->getOp() == glslang::EOpLinkerObjects) continue;  // declarations, not uses
        n->traverse(&finder);
    }
    return finder.used;
}

// Every OpFMul decorated NoContraction, so that the optimizer's folding rules
// (MergeMulAddArithmetic and MergeMulSubArithmetic) keep a product and a sum
// apart, as the reference compiles them: GLSL 4.60 §4.7.1 allows the fusion,
// but it changes the rounding (fma(FLT_MAX, FLT_MAX, -inf) is -inf where the
// unfused inf - inf is NaN). An fma() in the source stays one.
std::vector<uint32_t> without_contraction(const std::vector<uint32_t>& spirv) {
    constexpr uint32_t kOpFMul = 133, kOpDecorate = 71, kNoContraction = 42;
    if (spirv.size() < 5) return spirv;
    std::vector<uint32_t> products;
    size_t annotations = 0;  // where the decorations go
    for (size_t i = 5; i < spirv.size();) {
        const uint32_t op = spirv[i] & 0xffff, words = spirv[i] >> 16;
        if (words == 0 || i + words > spirv.size()) return spirv;  // the validator reports it
        // The annotation section follows the preamble and debug instructions:
        // capabilities, extensions, imports, the memory model, entry points,
        // execution modes, OpSource* (OpSourceContinued is 2) and names (SPIR-V 1.0 §2.4).
        const bool preamble = (op >= 2 && op <= 8) || op == 10 || op == 11 ||
                              (op >= 14 && op <= 17) || op == 330 || op == 331;
        if (!preamble && !annotations) annotations = i;
        if (op == kOpFMul && words >= 3) products.push_back(spirv[i + 2]);
        i += words;
    }
    if (products.empty() || !annotations) return spirv;
    std::vector<uint32_t> out(spirv.begin(), spirv.begin() + std::ptrdiff_t(annotations));
    for (uint32_t id : products)
        out.insert(out.end(), {(3u << 16) | kOpDecorate, id, kNoContraction});
    out.insert(out.end(), spirv.begin() + std::ptrdiff_t(annotations), spirv.end());
    return out;
}

std::vector<uint32_t> optimize(const std::vector<uint32_t>& input, const ShaderSource& sh,
                               spv_target_env env = SPV_ENV_VULKAN_1_0) {
    const std::vector<uint32_t> spirv = without_contraction(input);
    spvtools::Optimizer opt(env);
    std::string messages;
    opt.SetMessageConsumer(
        [&](spv_message_level_t level, const char*, const spv_position_t&, const char* m) {
            if (level <= SPV_MSG_ERROR) messages += std::string(m) + "\n";
        });
    opt.RegisterPerformancePasses();
    std::vector<uint32_t> out;
    // Uniform blocks may be std430 (shared ones are, as Mesa lays them out).
    spvtools::ValidatorOptions validate;
    validate.SetUniformBufferStandardLayout(true);
    spvtools::OptimizerOptions options;
    options.set_validator_options(validate);
    if (!opt.Run(spirv.data(), spirv.size(), &out, options)) {
        fail("{} ({} shader): SPIR-V optimizer failed: {}", sh.label, stage_name(sh.stage),
             messages);
    }
    return out;
}

StageWork prepare(const ShaderSource& sh, Dialect dialect, const LocationPlan& plan) {
    StageWork w;
    w.src = &sh;
    w.version = detect_version(sh.source, dialect);
    w.preprocessed = preprocess(sh, w.version);
    w.upgraded = upgrade_glsl(w.preprocessed, sh.stage, w.version, plan, sh.label);
    w.shader = parse_upgraded(w.upgraded.source, sh);
    return w;
}

}  // namespace

GlslVersion detect_version(std::string_view src, Dialect dialect) {
    GlslVersion v{dialect == Dialect::ES ? 100 : 110, dialect == Dialect::ES};
    // #version must come before anything but comments and whitespace.
    size_t i = 0;
    while (i < src.size()) {
        char c = src[i];
        if (c == ' ' || c == '\t' || c == '\r' || c == '\n') {
            ++i;
        } else if (src.substr(i, 2) == "//") {
            while (i < src.size() && src[i] != '\n') ++i;
        } else if (src.substr(i, 2) == "/*") {
            size_t e = src.find("*/", i + 2);
            i = e == std::string_view::npos ? src.size() : e + 2;
        } else {
            break;
        }
    }
    if (i >= src.size() || src[i] != '#') return v;
    size_t eol = src.find('\n', i);
    std::string line(
        src.substr(i, eol == std::string_view::npos ? std::string_view::npos : eol - i));
    std::istringstream in(line.substr(1));
    std::string word, profile;
    int number = 0;
    in >> word;
    if (word != "version") return v;
    if (!(in >> number)) return v;
    in >> profile;
    v.number = number;
    v.es = profile == "es" || number == 100;
    return v;
}

namespace {
LinkedProgram link_uncached(const std::vector<ShaderSource>& shaders,
                            const std::map<std::string, uint32_t>& attrib_bindings,
                            Dialect dialect);
}

std::string program_key(const std::vector<ShaderSource>& shaders,
                        const std::map<std::string, uint32_t>& attrib_bindings, Dialect dialect) {
    std::string key = std::to_string(int(dialect));
    for (const auto& s : shaders) key += "\x01" + std::to_string(int(s.stage)) + "\x02" + s.source;
    for (const auto& [name, loc] : attrib_bindings)
        key += "\x03" + name + "=" + std::to_string(loc);
    return key;
}

// The row-major element index of "B[i][j]" in an array of blocks of the
// given dimensions (0 for a block that is no array).
uint32_t element_of(const std::string& name, const std::vector<uint32_t>& dims) {
    uint32_t index = 0;
    size_t at = name.find('[');
    for (size_t d = 0; at != std::string::npos && d < dims.size(); ++d) {
        index = index * dims[d] + uint32_t(std::stoul(name.substr(at + 1)));
        at = name.find('[', at + 1);
    }
    return index;
}

LinkedProgram link_program(const std::vector<ShaderSource>& shaders,
                           const std::map<std::string, uint32_t>& attrib_bindings,
                           Dialect dialect) {
    // The driver links each program when the trace calls glLinkProgram and
    // the functional GPU links it again from the command stream: the same
    // sources, bindings and dialect give the same program, so a process
    // links each once. (Labels only name shaders in errors, and a failed
    // link is not kept: it fails again with its own labels.)
    static std::mutex mutex;
    static std::map<std::string, LinkedProgram> linked;
    std::string key = program_key(shaders, attrib_bindings, dialect);
    {
        std::lock_guard<std::mutex> lock(mutex);
        if (auto it = linked.find(key); it != linked.end()) return it->second;
    }
    // Then the disk cache (program_cache.hpp), which keeps only successes.
    DiskCache* disk = disk_cache();
    std::optional<LinkedProgram> cached;
    if (disk)
        if (auto bytes = disk->get("link" + key)) cached = decode_program(*bytes);
    LinkedProgram p =
        cached ? std::move(*cached) : link_uncached(shaders, attrib_bindings, dialect);
    if (disk && !cached) disk->put("link" + key, encode_program(p));
    std::lock_guard<std::mutex> lock(mutex);
    return linked.emplace(std::move(key), std::move(p)).first->second;
}

namespace {

// A uniform's initializer, evaluated as glslang folds a constant of the same
// declaration, into the default block's initial bytes at the uniform's
// place (its elements, columns and components as laid out).
void initialize_uniform(ProgramInterface& iface, const Upgraded::UniformInit& init,
                        const ShaderSource& sh) {
    const Uniform* u = nullptr;
    for (const Uniform& x : iface.uniforms)
        if (x.name == init.name && !x.is_sampler()) u = &x;
    if (!u) return;  // not active: nothing reads it
    const std::string text =
        "#version 450\n" + init.declaration + "\nvoid main() { " + init.source_name + "; }\n";
    // A TShader makes its own pool the thread's and frees it when it goes:
    // the program being linked keeps allocating from the one it had.
    glslang::TPoolAllocator& pool = glslang::GetThreadPoolAllocator();
    struct Restore {
        glslang::TPoolAllocator& pool;
        ~Restore() { glslang::SetThreadPoolAllocator(&pool); }
    } restore{pool};
    glslang::TShader s(EShLangVertex);
    const char* str = text.c_str();
    s.setStrings(&str, 1);
    if (!s.parse(GetDefaultResources(), 450, ECoreProfile, false, false, EShMsgDefault))
        fail("{} ({} shader): the initializer of uniform {} is not a constant expression: {}",
             sh.label, stage_name(sh.stage), init.name, s.getInfoLog());
    struct Finder : glslang::TIntermTraverser {
        const glslang::TConstUnionArray* values = nullptr;
        void visitConstantUnion(glslang::TIntermConstantUnion* c) override {
            if (!values) values = &c->getConstArray();
        }
    } finder;
    s.getIntermediate()->getTreeRoot()->traverse(&finder);
    const uint32_t cols = gl_type_columns(u->gl_type), rows = gl_type_components(u->gl_type);
    const size_t n = size_t(u->array_size) * cols * rows;
    if (!finder.values || size_t(finder.values->size()) != n)
        fail("{} ({} shader): the initializer of uniform {} gives {} values for {}", sh.label,
             stage_name(sh.stage), init.name, finder.values ? finder.values->size() : 0, n);
    std::vector<uint8_t>& bytes = iface.default_block_initial;
    bytes.resize(iface.default_block_size, 0);
    const bool is_float = [&] {
        switch (u->gl_type) {
            case GL_INT:
            case GL_INT_VEC2:
            case GL_INT_VEC3:
            case GL_INT_VEC4:
            case GL_UNSIGNED_INT:
            case GL_UNSIGNED_INT_VEC2:
            case GL_UNSIGNED_INT_VEC3:
            case GL_UNSIGNED_INT_VEC4:
            case GL_BOOL:
            case GL_BOOL_VEC2:
            case GL_BOOL_VEC3:
            case GL_BOOL_VEC4:
                return false;
            default:
                return true;
        }
    }();
    size_t k = 0;
    for (uint32_t e = 0; e < u->array_size; ++e)
        for (uint32_t c = 0; c < cols; ++c)
            for (uint32_t r = 0; r < rows; ++r, ++k) {
                const glslang::TConstUnion& v = (*finder.values)[int(k)];
                uint32_t bits = 0;
                switch (v.getType()) {
                    case glslang::EbtFloat:
                    case glslang::EbtDouble:
                        bits = is_float ? std::bit_cast<uint32_t>(float(v.getDConst()))
                                        : uint32_t(int32_t(v.getDConst()));
                        break;
                    case glslang::EbtInt:
                        bits = is_float ? std::bit_cast<uint32_t>(float(v.getIConst()))
                                        : uint32_t(v.getIConst());
                        break;
                    case glslang::EbtUint:
                        bits = is_float ? std::bit_cast<uint32_t>(float(v.getUConst()))
                                        : v.getUConst();
                        break;
                    case glslang::EbtBool:
                        bits = v.getBConst() ? (is_float ? std::bit_cast<uint32_t>(1.0f) : 1u) : 0u;
                        break;
                    default:
                        fail("{}: uniform {}: an initializer of this type is not supported",
                             sh.label, init.name);
                }
                const size_t at =
                    size_t(u->offset) + e * u->array_stride + c * u->matrix_stride + r * 4;
                if (at + 4 > bytes.size())
                    fail("{}: uniform {}: its initializer falls outside the default block",
                         sh.label, init.name);
                std::memcpy(bytes.data() + at, &bits, 4);
            }
}

LinkedProgram link_uncached(const std::vector<ShaderSource>& shaders,
                            const std::map<std::string, uint32_t>& attrib_bindings,
                            Dialect dialect) {
    init_glslang();
    if (shaders.empty()) fail("program has no shaders attached");
    std::vector<const ShaderSource*> order;
    for (const auto& s : shaders) order.push_back(&s);
    std::stable_sort(order.begin(), order.end(),
                     [](auto* a, auto* b) { return a->stage < b->stage; });
    // Desktop GL links several shaders of one stage as compilation units of
    // one (GL 4.6 §7.3, GLSL 4.60 §2.1); ES does not (ES 3.2 §7.3 makes it
    // a link error).
    std::vector<std::vector<const ShaderSource*>> stages;
    for (const ShaderSource* sh : order) {
        if (!stages.empty() && stages.back().front()->stage == sh->stage) {
            if (detect_version(sh->source, dialect).es)
                fail("{} and {}: more than one {} shader attached to an OpenGL ES program",
                     stages.back().front()->label, sh->label, stage_name(sh->stage));
            stages.back().push_back(sh);
        } else {
            stages.push_back({sh});
        }
    }

    // Sampler bindings, one per sampler uniform name across the program (0 is
    // the default uniform block).
    std::map<std::string, uint32_t> sampler_bindings;
    for (const auto* sh : order) {
        const GlslVersion v = detect_version(sh->source, dialect);
        for (const auto& n : sampler_uniforms(preprocess(*sh, v), v))
            if (!sampler_bindings.count(n))
                sampler_bindings[n] = static_cast<uint32_t>(sampler_bindings.size() + 1);
    }
    // Pass 1, stage by stage: inputs take the previous stage's output
    // locations; glslang assigns this stage's outputs. Every unit of a stage
    // follows the same plan.
    std::vector<LocationPlan> plans(stages.size());
    for (auto& pl : plans) pl.samplers = sampler_bindings;
    std::map<std::string, uint32_t> previous_outputs;
    uint32_t previous_end = 0;
    auto prepare_stage = [&](size_t i) {
        std::vector<StageWork> units;
        for (const ShaderSource* sh : stages[i]) units.push_back(prepare(*sh, dialect, plans[i]));
        return units;
    };
    for (size_t i = 0; i < stages.size(); ++i) {
        const Stage stage = stages[i].front()->stage;
        plans[i].inputs = stage == Stage::Vertex ? attrib_bindings : previous_outputs;
        // A compatibility varying read per vertex (_gs_in_X, compat_builtins.hpp)
        // takes the location of the stage before's _gs_X or _gs_out_X.
        if (stage != Stage::Vertex)
            for (const auto& [name, loc] : previous_outputs) {
                if (name.rfind("_gs_", 0) != 0 || name.rfind("_gs_in_", 0) == 0) continue;
                const bool per_vertex = name.rfind("_gs_out_", 0) == 0;
                plans[i].inputs.emplace("_gs_in_" + name.substr(per_vertex ? 8 : 4), loc);
            }
        std::vector<StageWork> units = prepare_stage(i);
        // GLSL ES 3.00 §4.3.4: "Only those fragment inputs statically used
        // (i.e. read) in the fragment shader must be declared as outputs in
        // the vertex shader; declaring superfluous vertex shader outputs is
        // permissible." (GLSL ES 1.00 §4.3.5 and GLSL 4.60 §4.3.4 say the
        // same of varyings and of every stage's inputs.)
        if (i > 0) {
            const ShaderSource& before = *stages[i - 1].back();
            for (StageWork& w : units)
                for (const std::string& name : used_inputs(w))
                    // A compatibility varying the stage before does not
                    // write is undefined, not an error (GLSL 1.20 §7.6).
                    if (!previous_outputs.count(name) && name.rfind("_gs_", 0) != 0)
                        fail(
                            "link error in program ({} + {}): the {} shader reads input '{}', "
                            "which the {} shader does not declare as an output",
                            before.label, w.src->label, stage_name(stage), name,
                            stage_name(before.stage));
            // Inputs declared and never read have no output to take a
            // location from: they get their own, past the previous stage's
            // outputs, so that none shares a location with another.
            bool added = false;
            for (StageWork& w : units)
                for (const auto& [name, size] : declared_inputs(w))
                    if (!plans[i].inputs.count(name)) {
                        plans[i].inputs[name] = previous_end;
                        previous_end += size;
                        added = true;
                    }
            if (added) units = prepare_stage(i);
        }
        const StageOutputs outs = output_locations(units);
        plans[i].outputs = outs.locations;
        previous_outputs = outs.locations;
        previous_end = outs.end;
    }

    // Pass 2: every location explicit, then link the whole program.
    std::vector<StageWork> work;
    for (size_t i = 0; i < stages.size(); ++i)
        for (StageWork& w : prepare_stage(i)) work.push_back(std::move(w));
    for (const StageWork& w : work)
        if (!w.upgraded.initialized_uniforms.empty())
            fail(
                "{} ({} shader): uniform {} of a struct type has an initializer (GLSL 4.60 "
                "§4.3.5), which is not supported",
                w.src->label, stage_name(w.src->stage), w.upgraded.initialized_uniforms.front());
    // Uniform blocks with layout(binding = N) in the source start at binding
    // point N (GL 4.6 §7.6.2); read before the IO mapper gives the others
    // bindings of its own.
    std::map<std::string, uint32_t> block_bindings;
    for (auto& w : work)
        for_each_declared(w.shader->getIntermediate(), [&](glslang::TIntermSymbol* sym) {
            const glslang::TQualifier& q = sym->getQualifier();
            if (sym->getType().getBasicType() != glslang::EbtBlock ||
                q.storage != glslang::EvqUniform || !q.hasBinding())
                return;
            block_bindings[std::string(sym->getType().getTypeName().c_str())] = q.layoutBinding;
        });
    // The dimensions of each array of blocks, for its elements' bindings.
    std::map<std::string, std::vector<uint32_t>> block_dims;
    for (auto& w : work)
        for_each_declared(w.shader->getIntermediate(), [&](glslang::TIntermSymbol* sym) {
            const glslang::TType& t = sym->getType();
            if (t.getBasicType() != glslang::EbtBlock || !t.isArray() ||
                sym->getQualifier().storage != glslang::EvqUniform)
                return;
            std::vector<uint32_t> dims;
            for (int d = 0; d < t.getArraySizes()->getNumDims(); ++d)
                dims.push_back(uint32_t(t.getArraySizes()->getDimSize(d)));
            block_dims[std::string(t.getTypeName().c_str())] = dims;
        });
    glslang::TProgram program;
    for (auto& w : work) program.addShader(w.shader.get());
    if (!program.link(kLinkMessages) || !program.mapIO()) {
        std::string labels;
        for (auto& w : work) labels += (labels.empty() ? "" : " + ") + w.src->label;
        fail("link error in program ({}): {}", labels, program.getInfoLog());
    }
    // GL 4.6 §7.6.2.2: "All members of a named uniform block declared with
    // a shared or std140 layout qualifier are considered active, even if
    // they are not referenced in any shader in the program. The uniform
    // block itself is also considered active, even if no member of the
    // block is referenced." (A trace asks for such blocks by name.)
    program.buildReflection(EShReflectionDefault | EShReflectionSeparateBuffers |
                            EShReflectionAllBlockVariables | EShReflectionSharedStd140UBO);

    std::map<std::string, std::string> renamed;
    std::map<std::string, uint32_t> sampler_units, uniform_locations;
    for (auto& w : work) {
        renamed.insert(w.upgraded.renamed.begin(), w.upgraded.renamed.end());
        sampler_units.insert(w.upgraded.sampler_units.begin(), w.upgraded.sampler_units.end());
        uniform_locations.insert(w.upgraded.uniform_locations.begin(),
                                 w.upgraded.uniform_locations.end());
    }

    LinkedProgram linked;
    ProgramInterface& iface = linked.iface;
    glslang::TLayoutPacking packing = glslang::ElpStd140;
    for (int i = 0; i < program.getNumUniformBlocks(); ++i) {
        const auto& b = program.getUniformBlock(i);
        if (b.name != kDefaultUniformBlock) {
            if (b.size <= 0) continue;
            if (b.getType() && b.getType()->getQualifier().layoutPacking != glslang::ElpStd140 &&
                b.getType()->getQualifier().layoutPacking != glslang::ElpStd430)
                fail("uniform block {}: only std140, std430 and shared blocks are supported",
                     b.name);
            if (iface.blocks.size() == gcs::kMaxUniformBlocks)
                fail("uniform block {}: more than {} uniform blocks in one program", b.name,
                     gcs::kMaxUniformBlocks);
            UniformBlock ub{app_name(b.name, renamed), static_cast<uint32_t>(b.getBinding()),
                            static_cast<uint32_t>(b.size)};
            // An element of an array of blocks, B[i] (or B[i][j]), starts at
            // the array's binding + its index in row-major order (GLSL 4.60
            // §4.4.5: "each element of the array ... is bound to binding + i").
            const std::string base = b.name.substr(0, b.name.find('['));
            if (auto it = block_bindings.find(base); it != block_bindings.end())
                ub.initial_binding = it->second + element_of(b.name, block_dims[base]);
            iface.blocks.push_back(std::move(ub));
            continue;
        }
        iface.default_block_size = static_cast<uint32_t>(b.size);
        if (b.getType()) packing = b.getType()->getQualifier().layoutPacking;
    }
    // Block indices as Mesa numbers them (its GLSL linker gathers the blocks
    // stage by stage, each stage's in the order declared): a trace may bind
    // blocks by index without ever asking for one by name (piglit's
    // shader_runner does).
    {
        std::vector<std::string> declared;
        for (auto& w : work)
            for (const std::string& n : uniform_blocks(w.preprocessed))
                if (std::find(declared.begin(), declared.end(), n) == declared.end())
                    declared.push_back(n);
        auto rank = [&](const UniformBlock& b) {
            const std::string base = b.name.substr(0, b.name.find('['));
            const auto it = std::find(declared.begin(), declared.end(), base);
            return size_t(it - declared.begin());
        };
        std::stable_sort(
            iface.blocks.begin(), iface.blocks.end(),
            [&](const UniformBlock& a, const UniformBlock& b) { return rank(a) < rank(b); });
    }
    // With every block variable listed, an array of structs appears both
    // element by element ("l[0].p") and once more as "l.p"; keep the former.
    std::set<std::string> reflected;
    for (int i = 0; i < program.getNumUniformVariables(); ++i)
        reflected.insert(program.getUniform(i).name);
    auto duplicate = [&](const std::string& name) {
        for (size_t dot = name.find('.'); dot != std::string::npos; dot = name.find('.', dot + 1)) {
            std::string as_array = name.substr(0, dot) + "[0]" + name.substr(dot);
            if (reflected.count(as_array)) return true;
        }
        return false;
    };
    // Uniforms of struct type or arrays of arrays that hold samplers, by
    // name: their flattened samplers, which all take their slots when the
    // first of them is reflected. The binding the IO mapper gave the
    // variable is its SPIR-V Binding: the lowering finds the first slot by it.
    struct Aggregate {
        std::vector<std::pair<std::string, uint32_t>> leaves;
        int binding = -1;
    };
    std::map<std::string, Aggregate> aggregates;
    for (auto& w : work)
        for_each_declared(
            program.getIntermediate(language(w.src->stage)), [&](glslang::TIntermSymbol* sym) {
                const glslang::TType& t = sym->getType();
                if (t.getQualifier().storage != glslang::EvqUniform || !reflected_in_pieces(t))
                    return;
                Aggregate a;
                sampler_leaves(t, app_name(sym->getName().c_str(), renamed), a.leaves);
                a.binding =
                    t.getQualifier().hasBinding() ? int(t.getQualifier().layoutBinding) : -1;
                if (!a.leaves.empty())
                    aggregates.try_emplace(app_name(sym->getName().c_str(), renamed), std::move(a));
            });
    std::map<std::string, uint32_t> aggregate_slot;  // leaf name -> its first slot
    uint32_t location = 0;
    for (int i = 0; i < program.getNumUniformVariables(); ++i) {
        const auto& r = program.getUniform(i);
        if (duplicate(r.name)) continue;
        Uniform u;
        u.name = app_name(r.name, renamed);
        if (u.name.size() > 3 && u.name.compare(u.name.size() - 3, 3, "[0]") == 0)
            u.name.resize(u.name.size() - 3);
        u.gl_type = static_cast<uint32_t>(r.glDefineType);
        u.array_size = static_cast<uint32_t>(std::max(1, r.size));
        u.location = location;
        location += u.array_size;
        if (gl_type_is_sampler(u.gl_type)) {
            // The name as reflected, before its "[0]" was taken off: an
            // aggregate's pieces are named that way ("s[0]", "s[1].t").
            const std::string full = app_name(r.name, renamed);
            const std::string var = full.substr(0, full.find_first_of("[."));
            if (auto ag = aggregates.find(var); ag != aggregates.end() && full != var) {
                u.name = full;
                // The whole aggregate's slots at its first reflected member.
                if (!aggregate_slot.count(ag->second.leaves.front().first)) {
                    if (ag->second.binding >= 0)
                        iface.sampler_binding_slot[uint32_t(ag->second.binding)] =
                            iface.num_sampler_slots;
                    for (const auto& [leaf, n] : ag->second.leaves) {
                        aggregate_slot[leaf] = iface.num_sampler_slots;
                        iface.num_sampler_slots += n;
                    }
                }
                auto at = aggregate_slot.find(u.name);
                // An inner array reflected as "s.t[0]", its "[0]" taken off above.
                if (at == aggregate_slot.end()) {
                    at = aggregate_slot.find(u.name + "[0]");
                    if (at != aggregate_slot.end()) u.name += "[0]";
                }
                if (at == aggregate_slot.end())
                    fail("uniform {}: not among the samplers of {}", u.name, var);
                u.sampler_slot = static_cast<int32_t>(at->second);
                if (auto su = sampler_units.find(u.name); su != sampler_units.end())
                    u.initial_unit = su->second;
                iface.uniforms.push_back(std::move(u));
                continue;
            }
            u.sampler_slot = static_cast<int32_t>(iface.num_sampler_slots);
            if (auto su = sampler_units.find(u.name); su != sampler_units.end())
                u.initial_unit = su->second;
            // A sampler or an array of them: one reflected entry, whose
            // binding is its variable's.
            iface.sampler_binding_slot[static_cast<uint32_t>(r.getBinding())] =
                iface.num_sampler_slots;
            iface.num_sampler_slots += u.array_size;
        } else {
            // Only the default block's members are loose uniforms.
            if (r.index >= 0 && r.index < program.getNumUniformBlocks() &&
                program.getUniformBlock(r.index).name != kDefaultUniformBlock) {
                location -= u.array_size;
                continue;
            }
            u.offset = r.offset;
            u.array_stride = static_cast<uint32_t>(std::max(0, r.arrayStride));
            // An array's stride under the block's packing rules, as the
            // SPIR-V's ArrayStride has it: reflection gives a tightly packed
            // stride (4 for float x[4]) where std140 rounds each element up
            // to 16 bytes (GL 4.6 §7.6.2.2, rule 4).
            if (const glslang::TType* t = r.getType(); t && t->isArray() && !t->isStruct()) {
                int size = 0, stride = 0;
                glslang::TIntermediate::getBaseAlignment(
                    *t, size, stride, packing,
                    t->getQualifier().layoutMatrix == glslang::ElmRowMajor);
                u.array_stride = static_cast<uint32_t>(stride);
            }
            if (u.array_size > 1 && u.array_stride == 0) {
                fail("uniform {}: glslang reported no array stride", u.name);
            }
            if (gl_type_columns(u.gl_type) > 1 && r.getType()) {
                // The column stride under the block's packing rules.
                glslang::TType elem(*r.getType(), 0);
                const glslang::TType& m = r.getType()->isArray() ? elem : *r.getType();
                int size = 0, stride = 0;
                // A row-major matrix's: the stride between its rows.
                const bool row_major = m.getQualifier().layoutMatrix == glslang::ElmRowMajor;
                glslang::TIntermediate::getBaseAlignment(m, size, stride, packing, row_major);
                u.matrix_stride = static_cast<uint32_t>(stride);
            }
        }
        iface.uniforms.push_back(std::move(u));
    }
    for (Uniform& u : iface.uniforms)
        if (auto it = uniform_locations.find(u.name); it != uniform_locations.end())
            u.explicit_location = int32_t(it->second);
    for (const StageWork& w : work)
        for (const Upgraded::UniformInit& init : w.upgraded.uniform_inits)
            initialize_uniform(iface, init, *w.src);
    for (int i = 0; i < program.getNumPipeInputs(); ++i) {
        const auto& r = program.getPipeInput(i);
        const glslang::TType* t = r.getType();
        if (!t || t->getQualifier().builtIn != glslang::EbvNone) continue;
        if (work.front().src->stage != Stage::Vertex) break;
        Attribute a;
        a.name = app_name(r.name, renamed);
        a.gl_type = static_cast<uint32_t>(r.glDefineType);
        a.location = t->getQualifier().hasLocation() ? t->getQualifier().layoutLocation : 0;
        a.slots = gl_type_columns(a.gl_type) * static_cast<uint32_t>(std::max(1, r.size));
        iface.attributes.push_back(std::move(a));
    }
    if (work.back().src->stage == Stage::Fragment)
        for (int i = 0; i < program.getNumPipeOutputs(); ++i) {
            const auto& r = program.getPipeOutput(i);
            const glslang::TType* t = r.getType();
            if (!t || t->getQualifier().builtIn != glslang::EbvNone) continue;
            FragmentOutput o;
            o.name = app_name(r.name, renamed);
            o.location = t->getQualifier().hasLocation() ? t->getQualifier().layoutLocation : 0;
            iface.outputs.push_back(std::move(o));
        }

    for (size_t i = 0; i < work.size(); ++i) {
        const StageWork& w = work[i];
        if (i > 0 && work[i - 1].src->stage == w.src->stage) {
            // A further unit of the stage just made: its source follows.
            linked.stages.back().upgraded_source += "\n" + w.upgraded.source;
            continue;
        }
        CompiledStage cs;
        cs.stage = w.src->stage;
        cs.original_version = w.version;
        cs.upgraded_source = w.upgraded.source;
        glslang::SpvOptions opts;
        opts.disableOptimizer = true;
        opts.validate = false;
        std::vector<uint32_t> spirv;
        spv::SpvBuildLogger logger;
        glslang::GlslangToSpv(*program.getIntermediate(language(cs.stage)), spirv, &logger, &opts);
        if (!logger.getAllMessages().empty() && spirv.empty()) {
            fail("{} ({} shader): SPIR-V generation failed: {}", w.src->label, stage_name(cs.stage),
                 logger.getAllMessages());
        }
        cs.spirv = optimize(spirv, *w.src, SPV_ENV_OPENGL_4_5);
        linked.stages.push_back(std::move(cs));
    }
    return linked;
}
}  // namespace

std::vector<uint32_t> compile_without_upgrade(const ShaderSource& sh, Dialect dialect) {
    init_glslang();
    const GlslVersion v = detect_version(sh.source, dialect);
    glslang::TShader s(language(sh.stage));
    const char* text = sh.source.c_str();
    s.setStrings(&text, 1);
    const EProfile profile = v.es ? EEsProfile : (v.number >= 150 ? ECoreProfile : ENoProfile);
    if (!s.parse(GetDefaultResources(), v.number, profile, false, false, EShMsgDefault))
        fail("{}", format_log(sh.label, sh.stage, s.getInfoLog(), sh.source));
    glslang::TProgram p;
    p.addShader(&s);
    if (!p.link(EShMsgDefault))
        fail("{}", format_log(sh.label, sh.stage, p.getInfoLog(), sh.source));
    std::vector<uint32_t> spirv;
    spv::SpvBuildLogger logger;
    glslang::SpvOptions opts;
    opts.disableOptimizer = true;
    opts.validate = false;
    glslang::GlslangToSpv(*p.getIntermediate(language(sh.stage)), spirv, &logger, &opts);
    // Without a SPIR-V target the header's version word is 0; it is SPIR-V 1.0.
    if (spirv.size() > 1 && spirv[1] == 0) spirv[1] = 0x00010000u;
    return optimize(spirv, sh, SPV_ENV_OPENGL_4_5);
}

void check_compiles(const ShaderSource& shader, Dialect dialect) {
    // A shader that compiled once compiles again (the disk cache keeps the
    // fact); one that failed is compiled each time for its message.
    DiskCache* disk = disk_cache();
    const std::string key =
        fmt::format("compile{}\x01{}\x02", int(dialect), int(shader.stage)) + shader.source;
    if (disk && disk->get(key) == "ok") return;
    init_glslang();
    prepare(shader, dialect, LocationPlan{});
    if (disk) disk->put(key, "ok");
}

const CompiledStage* LinkedProgram::stage(Stage s) const {
    for (const auto& st : stages)
        if (st.stage == s) return &st;
    return nullptr;
}

namespace {

// "a[3]" -> ("a", 3); "a" -> ("a", 0); "s[1].f" -> ("s[1].f", 0).
std::pair<std::string, uint32_t> split_index(std::string_view name) {
    if (name.empty() || name.back() != ']') return {std::string(name), 0};
    size_t open = name.rfind('[');
    if (open == std::string_view::npos) return {std::string(name), 0};
    uint32_t idx = 0;
    for (size_t i = open + 1; i + 1 < name.size(); ++i) {
        char c = name[i];
        if (c < '0' || c > '9') return {std::string(name), 0};
        idx = idx * 10 + static_cast<uint32_t>(c - '0');
    }
    return {std::string(name.substr(0, open)), idx};
}

}  // namespace

std::optional<uint32_t> ProgramInterface::uniform_location(std::string_view name) const {
    for (const auto& u : uniforms)
        if (u.name == name) return u.location;
    auto [base, idx] = split_index(name);
    for (const auto& u : uniforms) {
        if (u.name == base && idx < u.array_size) return u.location + idx;
    }
    return std::nullopt;
}

const Uniform* ProgramInterface::uniform_at(uint32_t location, uint32_t* element) const {
    for (const auto& u : uniforms) {
        if (location >= u.location && location < u.location + u.array_size) {
            if (element) *element = location - u.location;
            return &u;
        }
    }
    return nullptr;
}

std::optional<uint32_t> ProgramInterface::attribute_location(std::string_view name) const {
    for (const auto& a : attributes)
        if (a.name == name) return a.location;
    return std::nullopt;
}

std::optional<uint32_t> ProgramInterface::block_index(std::string_view name) const {
    for (size_t i = 0; i < blocks.size(); ++i)
        if (blocks[i].name == name) return static_cast<uint32_t>(i);
    return std::nullopt;
}

uint32_t ProgramInterface::num_uniform_locations() const {
    uint32_t n = 0;
    for (const auto& u : uniforms) n = std::max(n, u.location + u.array_size);
    return n;
}

uint32_t gl_type_columns(uint32_t t) {
    switch (t) {
        case GL_FLOAT_MAT2:
        case GL_FLOAT_MAT2x3:
        case GL_FLOAT_MAT2x4:
            return 2;
        case GL_FLOAT_MAT3:
        case GL_FLOAT_MAT3x2:
        case GL_FLOAT_MAT3x4:
            return 3;
        case GL_FLOAT_MAT4:
        case GL_FLOAT_MAT4x2:
        case GL_FLOAT_MAT4x3:
            return 4;
        default:
            return 1;
    }
}

uint32_t gl_type_components(uint32_t t) {
    switch (t) {
        case GL_FLOAT:
        case GL_INT:
        case GL_UNSIGNED_INT:
        case GL_BOOL:
            return 1;
        case GL_FLOAT_VEC2:
        case GL_INT_VEC2:
        case GL_UNSIGNED_INT_VEC2:
        case GL_BOOL_VEC2:
        case GL_FLOAT_MAT2:
        case GL_FLOAT_MAT3x2:
        case GL_FLOAT_MAT4x2:
            return 2;
        case GL_FLOAT_VEC3:
        case GL_INT_VEC3:
        case GL_UNSIGNED_INT_VEC3:
        case GL_BOOL_VEC3:
        case GL_FLOAT_MAT3:
        case GL_FLOAT_MAT2x3:
        case GL_FLOAT_MAT4x3:
            return 3;
        case GL_FLOAT_VEC4:
        case GL_INT_VEC4:
        case GL_UNSIGNED_INT_VEC4:
        case GL_BOOL_VEC4:
        case GL_FLOAT_MAT4:
        case GL_FLOAT_MAT2x4:
        case GL_FLOAT_MAT3x4:
            return 4;
        default:
            return 1;
    }
}

namespace {

// Every sampler type of GL 4.6 Table 7.3 (less the multisample arrays'):
// its GLSL name and the texture target its unit's binding of which it reads.
struct SamplerType {
    uint32_t gl_type;
    const char* name;
    uint32_t target;
};
constexpr uint32_t k1D = 0x0DE0, k2D = 0x0DE1, k3D = 0x806F, kCube = 0x8513, kRect = 0x84F5,
                   k1DArray = 0x8C18, k2DArray = 0x8C1A, kBuffer = 0x8C2A, kCubeArray = 0x9009,
                   k2DMS = 0x9100;
constexpr SamplerType kSamplerTypes[] = {
    {0x8B5D, "sampler1D", k1D},
    {0x8B5E, "sampler2D", k2D},
    {0x8B5F, "sampler3D", k3D},
    {0x8B60, "samplerCube", kCube},
    {0x8B61, "sampler1DShadow", k1D},
    {0x8B62, "sampler2DShadow", k2D},
    {0x8B63, "sampler2DRect", kRect},
    {0x8B64, "sampler2DRectShadow", kRect},
    {0x8DC0, "sampler1DArray", k1DArray},
    {0x8DC1, "sampler2DArray", k2DArray},
    {0x8DC2, "samplerBuffer", kBuffer},
    {0x8DC3, "sampler1DArrayShadow", k1DArray},
    {0x8DC4, "sampler2DArrayShadow", k2DArray},
    {0x8DC5, "samplerCubeShadow", kCube},
    {0x8DC9, "isampler1D", k1D},
    {0x8DCA, "isampler2D", k2D},
    {0x8DCB, "isampler3D", k3D},
    {0x8DCC, "isamplerCube", kCube},
    {0x8DCD, "isampler2DRect", kRect},
    {0x8DCE, "isampler1DArray", k1DArray},
    {0x8DCF, "isampler2DArray", k2DArray},
    {0x8DD0, "isamplerBuffer", kBuffer},
    {0x8DD1, "usampler1D", k1D},
    {0x8DD2, "usampler2D", k2D},
    {0x8DD3, "usampler3D", k3D},
    {0x8DD4, "usamplerCube", kCube},
    {0x8DD5, "usampler2DRect", kRect},
    {0x8DD6, "usampler1DArray", k1DArray},
    {0x8DD7, "usampler2DArray", k2DArray},
    {0x8DD8, "usamplerBuffer", kBuffer},
    {0x900C, "samplerCubeArray", kCubeArray},
    {0x900D, "samplerCubeArrayShadow", kCubeArray},
    {0x900E, "isamplerCubeArray", kCubeArray},
    {0x900F, "usamplerCubeArray", kCubeArray},
    {0x9108, "sampler2DMS", k2DMS},
    {0x9109, "isampler2DMS", k2DMS},
    {0x910A, "usampler2DMS", k2DMS},
};

const SamplerType* sampler_type(uint32_t t) {
    for (const SamplerType& s : kSamplerTypes)
        if (s.gl_type == t) return &s;
    return nullptr;
}

}  // namespace

bool gl_type_is_sampler(uint32_t t) {
    return sampler_type(t) != nullptr;
}

uint32_t sampler_target(uint32_t gl_type) {
    const SamplerType* s = sampler_type(gl_type);
    return s ? s->target : 0;
}

const char* gl_type_name(uint32_t t) {
    switch (t) {
        case GL_FLOAT:
            return "float";
        case GL_FLOAT_VEC2:
            return "vec2";
        case GL_FLOAT_VEC3:
            return "vec3";
        case GL_FLOAT_VEC4:
            return "vec4";
        case GL_INT:
            return "int";
        case GL_INT_VEC2:
            return "ivec2";
        case GL_INT_VEC3:
            return "ivec3";
        case GL_INT_VEC4:
            return "ivec4";
        case GL_UNSIGNED_INT:
            return "uint";
        case GL_UNSIGNED_INT_VEC2:
            return "uvec2";
        case GL_UNSIGNED_INT_VEC3:
            return "uvec3";
        case GL_UNSIGNED_INT_VEC4:
            return "uvec4";
        case GL_BOOL:
            return "bool";
        case GL_BOOL_VEC2:
            return "bvec2";
        case GL_BOOL_VEC3:
            return "bvec3";
        case GL_BOOL_VEC4:
            return "bvec4";
        case GL_FLOAT_MAT2:
            return "mat2";
        case GL_FLOAT_MAT3:
            return "mat3";
        case GL_FLOAT_MAT4:
            return "mat4";
        case GL_FLOAT_MAT2x3:
            return "mat2x3";
        case GL_FLOAT_MAT2x4:
            return "mat2x4";
        case GL_FLOAT_MAT3x2:
            return "mat3x2";
        case GL_FLOAT_MAT3x4:
            return "mat3x4";
        case GL_FLOAT_MAT4x2:
            return "mat4x2";
        case GL_FLOAT_MAT4x3:
            return "mat4x3";
        default: {
            const SamplerType* st = sampler_type(t);
            return st ? st->name : "?";
        }
    }
}

}  // namespace gpusim::shader
