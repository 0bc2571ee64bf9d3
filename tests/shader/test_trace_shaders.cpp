// Every shader of every committed capture compiles, links, lowers to the
// native ISA and disassembles; and the GLSL ES 1.00 upgrade keeps each
// shader's meaning, checked differentially: the same shader compiled without
// the upgrade (glslang can build and translate an ES 1.00 AST, just not under
// Vulkan's rules) must compute the same outputs from the same random inputs.

#include <GLES3/gl32.h>
#include <gtest/gtest.h>

#include <bit>
#include <cstring>
#include <random>

#include "driver/gl_driver.hpp"
#include "func/pipeline.hpp"
#include "isa/interpreter.hpp"
#include "shader/lower.hpp"
#include "support/paths.hpp"
#include "support/shader_runner.hpp"

using namespace gpusim;

namespace {

struct Programs final : gcs::PacketSink {
    std::vector<gcs::ProgramPkt> list;
    void packet(gcs::Packet&& p) override {
        if (auto* x = std::get_if<gcs::ProgramPkt>(&p)) list.push_back(std::move(*x));
    }
};

float rnd(uint32_t a, uint32_t b, uint32_t seed) {
    uint32_t h = a * 0x9E3779B1u ^ (b + 0x7F4A7C15u) * 0x85EBCA77u ^ seed * 0xC2B2AE3Du;
    h ^= h >> 15;
    h *= 0x2C1B3C6Du;
    h ^= h >> 12;
    return float(h & 0xffffff) / float(0xffffff) * 2.0f - 1.0f;  // [-1, 1]
}

struct Inputs final : isa::Interpolator {
    uint32_t seed = 1;
    void interpolate(uint32_t slot, uint8_t, uint64_t mask, float* out) override {
        for (uint32_t l = 0; l < 64; ++l)
            if ((mask >> l) & 1) out[l] = rnd(slot, l, seed);
    }
};

// A texture lookup that is a smooth function of the coordinates.
struct Smooth final : isa::TextureSampler {
    void sample(const Request& r, float* const out[4]) override {
        for (uint32_t l = 0; l < r.width; ++l) {
            if (!((r.mask >> l) & 1)) continue;
            float s = r.coord[0][l], t = r.num_coords > 1 ? r.coord[1][l] : 0;
            if (r.op->proj) {
                const float q = r.coord[r.num_coords - 1][l];
                s /= q;
                t /= q;
            }
            out[0][l] = 0.5f + 0.5f * std::sin(3 * s + r.op->slot);
            out[1][l] = 0.5f + 0.5f * std::cos(2 * t);
            out[2][l] = 0.5f * (s - t);
            out[3][l] = 1.0f;
        }
    }
    void size(uint32_t, int32_t lod, uint32_t out[3]) override {
        out[0] = out[1] = 64u >> lod;
        out[2] = 1;
    }
    uint32_t levels(uint32_t) override { return 7; }  // 64 x 64 down to 1 x 1
};

// Uniform values: small integers (loop counts stay small), floats in [-1, 1].
std::vector<uint8_t> uniforms_for(const shader::ProgramInterface& iface, uint32_t seed) {
    std::vector<uint8_t> u(iface.default_block_size + 16, 0);
    for (const auto& un : iface.uniforms) {
        if (un.is_sampler()) continue;
        const uint32_t cols = shader::gl_type_columns(un.gl_type),
                       rows = shader::gl_type_components(un.gl_type);
        for (uint32_t e = 0; e < un.array_size; ++e)
            for (uint32_t c = 0; c < cols; ++c)
                for (uint32_t r = 0; r < rows; ++r) {
                    const size_t off =
                        size_t(un.offset) + e * un.array_stride + c * un.matrix_stride + r * 4;
                    const float f = rnd(un.location + e, c * 4 + r, seed);
                    uint32_t bits;
                    if (un.gl_type == GL_INT || un.gl_type == GL_INT_VEC2 ||
                        un.gl_type == GL_INT_VEC3 || un.gl_type == GL_INT_VEC4)
                        bits = static_cast<uint32_t>(int32_t(std::fabs(f) * 4));
                    else if (un.gl_type == GL_BOOL || un.gl_type == GL_BOOL_VEC2 ||
                             un.gl_type == GL_BOOL_VEC3 || un.gl_type == GL_BOOL_VEC4)
                        bits = f > 0;
                    else
                        bits = std::bit_cast<uint32_t>(f);
                    std::memcpy(u.data() + off, &bits, 4);
                }
    }
    return u;
}

// Runs one warp of `p` and returns each output's values per lane, keyed by
// (built-in, location).
std::map<std::pair<int, uint32_t>, std::vector<float>> run(const isa::Program& p,
                                                           const std::vector<uint8_t>& uniforms,
                                                           uint32_t seed) {
    constexpr uint32_t W = 16;
    isa::Warp w;
    w.prepare(p, W);
    w.lanes = (1u << W) - 1;
    w.quads = p.stage == uint8_t(shader::Stage::Fragment);
    Inputs interp;
    interp.seed = seed;
    Smooth tex;
    w.interp = &interp;
    w.sampler = &tex;
    w.uniforms = uniforms.data();
    w.uniform_bytes = static_cast<uint32_t>(uniforms.size());
    for (const auto& in : p.inputs) {
        for (size_t k = 0; k < in.regs.size(); ++k)
            for (uint32_t l = 0; l < W; ++l)
                w.freg(in.regs[k])[l] = in.builtin == isa::Builtin::None
                                            ? rnd(in.location * 4 + uint32_t(k), l, seed)
                                            : float(l);
    }
    isa::run(p, w);
    std::map<std::pair<int, uint32_t>, std::vector<float>> out;
    for (const auto& o : p.outputs) {
        auto& v = out[{int(o.builtin), o.location}];
        for (uint16_t r : o.regs)
            for (uint32_t l = 0; l < W; ++l)
                v.push_back((w.killed >> l) & 1 ? -12345.0f : w.freg(r)[l]);
    }
    return out;
}

struct Compiled {
    shader::LinkedProgram linked;
    shader::NativeProgram native;
};

Compiled compile(const gcs::ProgramPkt& p) {
    std::vector<shader::ShaderSource> srcs;
    for (const auto& s : p.shaders)
        srcs.push_back({static_cast<shader::Stage>(s.stage), s.source, s.label});
    std::map<std::string, uint32_t> bindings;
    for (const auto& b : p.attrib_bindings) bindings[b.name] = b.location;
    Compiled c;
    c.linked = shader::link_program(srcs, bindings, shader::Dialect::ES);
    c.native = shader::compile_native(c.linked, fmt::format("program {}", p.id));
    return c;
}

// Compares the upgraded program's stage with the same source compiled
// without the upgrade; returns the number of differing values.
size_t differential(const Compiled& c, shader::Stage stage, const std::string& original_source,
                    uint32_t seed) {
    const isa::Program* up = c.native.stage(stage);
    std::map<std::string, uint32_t> in_locs, out_locs;
    if (stage == shader::Stage::Vertex) {
        for (const auto& a : c.linked.iface.attributes) in_locs[a.name] = a.location;
        for (const auto& o : up->outputs) out_locs[o.name] = o.location;
    } else {
        for (const auto& o : c.native.stage(shader::Stage::Vertex)->outputs)
            in_locs[o.name] = o.location;
    }
    // A word the upgrade renamed (_gs_NAME) has its own name in the original.
    for (auto* locs : {&in_locs, &out_locs}) {
        std::map<std::string, uint32_t> original;
        for (const auto& [name, loc] : *locs)
            if (name.rfind("_gs_", 0) == 0) original[name.substr(4)] = loc;
        locs->insert(original.begin(), original.end());
    }
    shader::LowerOptions opt;
    opt.input_locations = &in_locs;
    opt.output_locations = &out_locs;
    opt.loose_uniforms = true;
    const auto spirv =
        shader::compile_without_upgrade({stage, original_source, "direct"}, shader::Dialect::ES);
    const isa::Program direct = shader::lower_to_isa(spirv, stage, c.linked.iface, "direct", opt);
    const auto uniforms = uniforms_for(c.linked.iface, seed);
    const auto a = run(*up, uniforms, seed), b = run(direct, uniforms, seed);
    // Outputs the shader writes exist in both; the upgraded vertex shader
    // also declares gl_PerVertex's unwritten members.
    size_t bad = 0, compared = 0;
    for (const auto& [key, va] : b) {
        auto it = a.find(key);
        if (it == a.end() || it->second.size() != va.size()) {
            bad += va.size();
            continue;
        }
        for (size_t i = 0; i < va.size(); ++i) {
            ++compared;
            const float x = it->second[i], y = va[i];
            if (std::isnan(x) && std::isnan(y)) continue;
            if (!(std::fabs(x - y) <= 1e-4f * (1 + std::fabs(x)))) ++bad;
        }
    }
    return compared ? bad : 1;
}

}  // namespace

class TraceShaders : public ::testing::TestWithParam<test::ManifestEntry> {};

TEST_P(TraceShaders, CompileLowerDisassembleAndMatchWithoutTheUpgrade) {
    Programs progs;
    driver::DriverOptions o;
    driver::replay_trace(GetParam().trace.string(), progs, o);
    ASSERT_FALSE(progs.list.empty());
    for (const auto& p : progs.list) {
        Compiled c = compile(p);
        for (const auto& s : p.shaders) {
            const auto stage = static_cast<shader::Stage>(s.stage);
            const isa::Program* isa = c.native.stage(stage);
            ASSERT_NE(isa, nullptr);
            // At least END (a depth-only pass's fragment shader does nothing else).
            ASSERT_GE(isa->code.size(), 1u);
            EXPECT_EQ(isa->code.back().op, isa::Op::END);
            const std::string dis = isa::disassemble(*isa);
            EXPECT_NE(dis.find("END"), std::string::npos);
            // The last stage before the rasterizer writes the position: the
            // evaluation shader where there is one (a vertex shader feeding a
            // control shader need not).
            const bool tessellated = c.native.stage(shader::Stage::TessEval) != nullptr;
            if (stage == (tessellated ? shader::Stage::TessEval : shader::Stage::Vertex)) {
                EXPECT_NE(isa->output(isa::Builtin::Position), nullptr) << s.label;
            }
            if (stage == shader::Stage::TessControl) {
                EXPECT_GT(isa->tess_output_vertices, 0u) << s.label;
                EXPECT_NE(dis.find("STPO"), std::string::npos)
                    << s.label << ": control shaders write patch memory";
            }
            if (stage == shader::Stage::TessEval) {
                EXPECT_NE(isa->tess_domain, isa::TessDomain::None) << s.label;
                EXPECT_NE(isa->input(isa::Builtin::TessCoord), nullptr) << s.label;
            }
            if (shader::detect_version(s.source, shader::Dialect::ES).number != 100) continue;
            // glslang reserves words in ES 1.00 that the dialect does not
            // (filter): such a source has no direct compile to compare with.
            try {
                shader::compile_without_upgrade({stage, s.source, "direct"}, shader::Dialect::ES);
            } catch (const Error& e) {
                std::cout << "[ NO DIRECT ] " << s.label << ": " << e.what() << "\n";
                continue;
            }
            for (uint32_t seed : {1u, 2u, 3u})
                EXPECT_EQ(differential(c, stage, s.source, seed), 0u)
                    << "program " << p.id << " " << s.label
                    << ": the upgraded shader computes something else";
        }
    }
}

INSTANTIATE_TEST_SUITE_P(Committed, TraceShaders, ::testing::ValuesIn(test::committed_traces()),
                         [](const auto& info) { return test::test_name(info.param.name); });

TEST(UpgradeDifferential, DetectsAChangeOfMeaning) {
    // The check must be able to fail: a shader compared with a version of
    // itself that samples at swapped coordinates differs.
    const std::string vs =
        "attribute vec4 p;\nvarying vec2 uv;\nvoid main() { uv = p.xy; gl_Position = p; }\n";
    const std::string fs =
        "precision mediump float;\nvarying vec2 uv;\nuniform sampler2D t;\n"
        "void main() { gl_FragColor = texture2D(t, uv); }\n";
    gcs::ProgramPkt p;
    p.shaders = {{0, "vs", vs}, {4, "fs", fs}};
    Compiled c = compile(p);
    EXPECT_EQ(differential(c, shader::Stage::Fragment, fs, 1), 0u);
    std::string changed = fs;
    changed.replace(changed.find("texture2D(t, uv)"), 16, "texture2D(t, uv.yx)");
    EXPECT_GT(differential(c, shader::Stage::Fragment, changed, 1), 0u);
}
