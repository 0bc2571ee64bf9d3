// The GLSL front end: the ES 1.00 upgrade keeps line numbers and meaning,
// interface locations match across stages, the default uniform block has one
// layout in every stage, and errors carry the shader's own line numbers.

#include <gtest/gtest.h>

#include <cstring>

#include "common/error.hpp"
#include "shader/frontend.hpp"
#include "shader/glsl_tokens.hpp"
#include "shader/upgrade.hpp"

using namespace gpusim;
using namespace gpusim::shader;

TEST(Tokens, JoinGivesTheSourceBack) {
    std::string src =
        "#version 100\n/* a\n b */ attribute vec4 p; // x\nvoid "
        "main(){gl_Position=p*1.5e-3;}\n#define X \\\n 1\n";
    auto toks = tokenize(src);
    EXPECT_EQ(join(toks), src);
    int newlines = 0;
    for (const auto& t : toks)
        if (t.kind == Token::Kind::Newline) ++newlines;
    EXPECT_EQ(newlines, 5);  // the continued #define's newline stays inside its token
}

TEST(Upgrade, Es100BecomesEs310OnTheSameLines) {
    std::string pre =
        "\nprecision mediump float;\nattribute vec4 a, b;\nvarying highp vec2 uv[2];\n"
        "uniform sampler2D texture;\nvoid main() {\n  gl_Position = a + b + texture2D(texture, "
        "uv[0]);\n}\n";
    LocationPlan plan;
    plan.inputs = {{"a", 3}};
    plan.outputs = {{"uv", 5}};
    Upgraded up = upgrade_glsl(pre, Stage::Vertex, {100, true}, plan, "test");
    EXPECT_EQ(up.target.number, 310);
    EXPECT_TRUE(up.target.es);
    const std::string& s = up.source;
    EXPECT_EQ(s.rfind("#version 310 es\n", 0), 0u) << s;
    EXPECT_NE(s.find("layout(location = 3) in vec4 a;"), std::string::npos) << s;
    // b has no binding: the lowest free location.
    EXPECT_NE(s.find("layout(location = 0) in vec4 b;"), std::string::npos) << s;
    EXPECT_NE(s.find("layout(location = 5) out highp vec2 uv[2];"), std::string::npos) << s;
    // texture() is a built-in function of ES 3.00 and later, so the sampler
    // of that name must not hide the call texture2D() becomes.
    EXPECT_NE(s.find("texture(_gs_texture, uv[0])"), std::string::npos) << s;
    EXPECT_EQ(up.renamed.at("_gs_texture"), "texture");
    // Everything after "#line 1" is on its original line.
    auto body = s.substr(s.find("#line 1\n") + 8);
    EXPECT_EQ(std::count(body.begin(), body.end(), '\n'), std::count(pre.begin(), pre.end(), '\n'));
    auto line_of = [](const std::string& text, const std::string& what) {
        return std::count(text.begin(), text.begin() + long(text.find(what)), '\n');
    };
    EXPECT_EQ(line_of(body, "gl_Position"), line_of(pre, "gl_Position"));
}

// Only words the target takes are renamed, as glslang decides for each
// dialect: "sample" is reserved in GLSL ES 3.10 (a keyword from 3.20 on,
// §3.7) and "smooth" a keyword from ES 3.00 on, but neither is in ES 1.00
// (§3.8), so both move; "float16_t" is a type only where
// GL_EXT_shader_explicit_arithmetic_types is enabled, so it stays a name.
TEST(Upgrade, RenamesOnlyWordsTheTargetTakes) {
    std::string pre =
        "precision mediump float;\nuniform sampler2D sample;\nvarying vec2 smooth;\n"
        "void main() { float float16_t = 0.5;\n"
        "  gl_FragColor = texture2D(sample, smooth) * float16_t; }\n";
    Upgraded up = upgrade_glsl(pre, Stage::Fragment, {100, true},
                               LocationPlan{{{"smooth", 0}}, {}, {}}, "fs");
    EXPECT_NE(up.source.find("texture(_gs_sample, _gs_smooth) * float16_t"), std::string::npos)
        << up.source;
    EXPECT_EQ(up.renamed.at("_gs_sample"), "sample");
    EXPECT_EQ(up.renamed.at("_gs_smooth"), "smooth");
    EXPECT_EQ(up.renamed.size(), 2u);
}

// "filter" is reserved from GLSL 1.30 and ES 3.00 on, but not in ES 1.00
// (its §3.7 lists every reserved word), and Mesa compiles an ES 1.00 function
// of that name; glslang reserves it in ES 1.00 too, so its own verdict on the
// source dialect is not enough: ES 1.00 sources are judged by the list.
TEST(Upgrade, AnEs100NameGlslangReservesIsRenamed) {
    std::string pre =
        "precision mediump float;\nfloat filter(float buffer) { return buffer; }\n"
        "void main() { gl_FragColor = vec4(filter(0.5)); }\n";
    Upgraded up = upgrade_glsl(pre, Stage::Fragment, {100, true}, LocationPlan{}, "fs");
    EXPECT_NE(up.source.find("float _gs_filter(float _gs_buffer)"), std::string::npos) << up.source;
    EXPECT_EQ(up.renamed.at("_gs_filter"), "filter");
    // A keyword of ES 1.00 stays what it is.
    EXPECT_NE(up.source.find("precision mediump float;"), std::string::npos) << up.source;
}

// A desktop 1.50 shader using the 1.30 interpolation qualifiers keeps them:
// "smooth", "flat" and "noperspective" are keywords in the source dialect
// too (GLSL 1.50 §3.6), so they are qualifiers, not names to move.
TEST(Upgrade, Glsl150QualifiersStayQualifiers) {
    std::string pre =
        "in vec4 p;\nsmooth out float s;\nflat out int f;\nnoperspective out vec2 n;\n"
        "void main() { s = p.x; f = 1; n = p.xy; gl_Position = p; }\n";
    LocationPlan plan;
    plan.inputs = {{"p", 0}};
    Upgraded up = upgrade_glsl(pre, Stage::Vertex, {150, false}, plan, "vs");
    EXPECT_TRUE(up.renamed.empty());
    EXPECT_NE(up.source.find("smooth out float s;"), std::string::npos) << up.source;
    EXPECT_NE(up.source.find("flat out int f;"), std::string::npos) << up.source;
}

// GLSL 4.60 §4.3.5: a uniform's initializer is its value at link time.
// glslang drops it from the default block it builds ("Ignoring initializer
// for uniform"); the link evaluates it as a constant and the block starts
// with its values, where the layout puts them: piglit's vs-fma-as-condition,
// gs-instance-id (an unsized array sized by its initializer, indexed with
// gl_InstanceID), fs-underflow-fma-compare-zero.
TEST(Frontend, UniformInitializersAreTheBlocksValuesAtLinkTime) {
    const std::string vs =
        "#version 400\nuniform vec4 c[] = vec4[](vec4(0.0, 1.0, 0.0, 1.0),\n"
        "  vec4(0.5), vec4(1.0, 0.0, 0.0, 1.0));\nuniform mat2 m = mat2(1.0, 2.0, 3.0, 4.0);\n"
        "uniform int k = 3 * 2;\nuniform bool b = true;\nin vec4 p;\nout vec4 col;\n"
        "void main() { col = c[gl_InstanceID] + vec4(m[1], float(k), b ? 1.0 : 0.0);\n"
        "  gl_Position = p; }\n";
    const LinkedProgram lp = link_program(
        {{Stage::Vertex, vs, "vs"},
         {Stage::Fragment, "#version 400\nin vec4 col;\nout vec4 o;\nvoid main() { o = col; }\n",
          "fs"}},
        {{"p", 0}}, Dialect::Desktop);
    const auto& bytes = lp.iface.default_block_initial;
    ASSERT_EQ(bytes.size(), lp.iface.default_block_size);
    auto at = [&](const std::string& name) -> const Uniform& {
        for (const Uniform& u : lp.iface.uniforms)
            if (u.name == name) return u;
        ADD_FAILURE() << name;
        return lp.iface.uniforms.front();
    };
    auto f32 = [&](size_t off) {
        float f;
        std::memcpy(&f, bytes.data() + off, 4);
        return f;
    };
    const Uniform& c = at("c");
    EXPECT_EQ(c.array_size, 3u) << "sized by its initializer";
    EXPECT_EQ(f32(size_t(c.offset) + 4), 1.0f);
    EXPECT_EQ(f32(size_t(c.offset) + c.array_stride + 8), 0.5f);
    EXPECT_EQ(f32(size_t(c.offset) + 2 * c.array_stride), 1.0f);
    const Uniform& m = at("m");
    EXPECT_EQ(f32(size_t(m.offset) + m.matrix_stride + 4), 4.0f) << "column 1, row 1";
    int32_t k = 0, b = 0;
    std::memcpy(&k, bytes.data() + at("k").offset, 4);
    std::memcpy(&b, bytes.data() + at("b").offset, 4);
    EXPECT_EQ(k, 6);
    EXPECT_EQ(b, 1);
    // One of a struct type stops the link, naming the shader and the uniform.
    try {
        link_program({{Stage::Vertex,
                       "#version 400\nstruct S { float x; };\nuniform S s = S(1.0);\nin vec4 "
                       "p;\nvoid main() { gl_Position = p * s.x; }\n",
                       "vs"},
                      {Stage::Fragment,
                       "#version 400\nout vec4 o;\nvoid main() { o = vec4(1.0); }\n", "fs"}},
                     {{"p", 0}}, Dialect::Desktop);
        FAIL() << "a struct initializer linked";
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("vs (vertex shader): uniform s of a struct type"),
                  std::string::npos)
            << e.what();
    }
}

// An extension can add keywords and built-in functions before the version
// that makes them core: with GL_ARB_tessellation_shader a 1.50 control
// shader's "patch out" is a qualifier, and with GL_ARB_shader_bit_encoding
// floatBitsToInt() (core in 3.30) is the built-in; neither moves. A
// function the shader itself defines under a name that is a built-in of
// the target only (fma, GLSL 4.00) does move.
TEST(Upgrade, ExtensionsKeepTheirKeywordsAndBuiltins) {
    std::string tcs =
        "#extension GL_ARB_tessellation_shader : require\nlayout(vertices = 3) out;\n"
        "patch out float p;\nvoid main() { p = 1.0; gl_TessLevelOuter[0] = 1.0; }\n";
    Upgraded up = upgrade_glsl(tcs, Stage::TessControl, {150, false}, LocationPlan{}, "tcs");
    EXPECT_TRUE(up.renamed.empty());
    EXPECT_NE(up.source.find("patch out float p;"), std::string::npos) << up.source;
    std::string fs =
        "#extension GL_ARB_shader_bit_encoding : require\nout vec4 c;\n"
        "float fma(float a, float b, float d) { return a * b + d; }\n"
        "void main() { c = vec4(float(floatBitsToInt(fma(1.0, 2.0, 3.0)))); }\n";
    up = upgrade_glsl(fs, Stage::Fragment, {150, false}, LocationPlan{}, "fs");
    EXPECT_NE(up.source.find("floatBitsToInt(_gs_fma(1.0, 2.0, 3.0))"), std::string::npos)
        << up.source;
    EXPECT_EQ(up.renamed.size(), 1u);
}

TEST(Upgrade, FragColorBecomesAnOutput) {
    std::string pre =
        "precision mediump float;\nvarying vec4 c;\nvoid main() { gl_FragColor = c; }\n";
    Upgraded up =
        upgrade_glsl(pre, Stage::Fragment, {100, true}, LocationPlan{{{"c", 2}}, {}, {}}, "fs");
    EXPECT_TRUE(up.declared_frag_color);
    EXPECT_NE(up.source.find("layout(location = 0) out highp vec4 _gs_FragColor;"),
              std::string::npos);
    EXPECT_NE(up.source.find("layout(location = 2) in vec4 c;"), std::string::npos);
    EXPECT_NE(up.source.find("_gs_FragColor = c;"), std::string::npos);
}

TEST(Frontend, VaryingsMatchByNameAndUniformBlockIsShared) {
    std::vector<ShaderSource> s = {
        {Stage::Vertex,
         "attribute vec3 pos;\nuniform mat4 mvp;\nuniform vec4 tint;\nvarying vec4 v_a;\nvarying "
         "vec2 v_b;\n"
         "void main(){ v_a = tint; v_b = pos.xy; gl_Position = mvp * vec4(pos, 1.0); }\n",
         "vs"},
        {Stage::Fragment,
         "precision mediump float;\nuniform vec4 tint;\nuniform float k;\nvarying vec2 "
         "v_b;\nvarying vec4 v_a;\n"
         "void main(){ gl_FragColor = v_a * tint * k + vec4(v_b, 0.0, 0.0); }\n",
         "fs"},
    };
    LinkedProgram p = link_program(s, {{"pos", 2}}, Dialect::ES);
    ASSERT_EQ(p.stages.size(), 2u);
    // One uniform block for both stages: mvp, tint, k each once.
    ASSERT_EQ(p.iface.uniforms.size(), 3u);
    EXPECT_EQ(p.iface.default_block_size, 84u);  // mat4 (64) + vec4 (16) + float (4)
    ASSERT_EQ(p.iface.attributes.size(), 1u);
    EXPECT_EQ(p.iface.attributes[0].location, 2u);
    auto loc = [&](const std::string& src, const std::string& name) {
        auto at = src.find(" " + name + ";");
        auto lay = src.rfind("location = ", at);
        return std::stoi(src.substr(lay + 11));
    };
    const auto& vs = p.stages[0].upgraded_source;
    const auto& fs = p.stages[1].upgraded_source;
    EXPECT_EQ(loc(vs, "v_a"), loc(fs, "v_a"));
    EXPECT_EQ(loc(vs, "v_b"), loc(fs, "v_b"));
    EXPECT_NE(loc(vs, "v_a"), loc(vs, "v_b"));
    EXPECT_GT(p.stages[0].spirv.size(), 5u);
    EXPECT_EQ(p.stages[0].spirv[0], 0x07230203u);  // the SPIR-V magic number
}

TEST(Frontend, CompileErrorUsesTheOriginalLineNumbers) {
    ShaderSource s{
        Stage::Fragment,
        "precision mediump float;\n\n\nvoid main() {\n    gl_FragColor = vec4(nope);\n}\n",
        "shader 9"};
    try {
        check_compiles(s, Dialect::ES);
        FAIL();
    } catch (const Error& e) {
        std::string m = e.what();
        EXPECT_NE(m.find("shader 9 (fragment shader) line 5: 'nope'"), std::string::npos) << m;
        EXPECT_NE(m.find("5 |     gl_FragColor = vec4(nope);"), std::string::npos) << m;
    }
}

// Mesa's preprocessor joins a line ending in a backslash to the next at
// every version (GLSL 4.20 §3.2 introduced the rule; glslang keeps it to
// 4.20 and later), and an extension whose features are core in the
// upgraded text may be required even where glslang does not know it
// (GL_ARB_arrays_of_arrays at 1.50). Lines after the join keep their
// numbers in messages.
TEST(Frontend, AcceptsWhatMesaAcceptsAtOldVersionsAndKeepsLineNumbers) {
    const std::string vs =
        "#version 150\n#extension GL_ARB_arrays_of_arrays : require\n#define SUM(a, b) \\\n"
        "  ((a) + (b))\nin vec4 p;\nout float v[2][2];\n"
        "void main() { v[0][0] = SUM(p.x, 1.0); v[0][1] = v[1][0] = v[1][1] = 0.0; "
        "gl_Position = p; }\n";
    const std::string fs =
        "#version 150\n#extension GL_ARB_arrays_of_arrays : require\nin float v[2][2];\n"
        "out vec4 c;\nvoid main() { c = vec4(v[0][0] + v[1][1]); }\n";
    EXPECT_NO_THROW(link_program({{Stage::Vertex, vs, "vs"}, {Stage::Fragment, fs, "fs"}}, {},
                                 Dialect::Desktop));
    ShaderSource bad{Stage::Vertex,
                     "#version 150\n#define ONE \\\n  1.0\nin vec4 p;\nvoid main() {\n"
                     "  gl_Position = p * nope;\n}\n",
                     "shader 4"};
    try {
        check_compiles(bad, Dialect::Desktop);
        FAIL();
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("shader 4 (vertex shader) line 6: 'nope'"),
                  std::string::npos)
            << e.what();
    }
}

// GL 4.6 §7.6.2.2: "shared" (the default) and "packed" layouts are the
// implementation's; Mesa lays both out as std430 wherever it has std430, and
// a capture's buffer contents follow its offsets. Blocks are numbered as Mesa
// numbers them: stage by stage, each in the order declared (a trace may bind
// blocks by index alone).
TEST(Frontend, UniformBlocksAreLaidOutAndNumberedAsMesaDoes) {
    const std::vector<ShaderSource> s = {
        {Stage::Vertex,
         "#version 150\nin vec4 p;\nuniform Zeta { float f[4]; };\n"
         "layout(std140) uniform Alpha { float g[4]; };\nuniform Mid { vec3 v; float w; };\n"
         "out vec4 c;\nvoid main() { c = vec4(f[1], g[2], v.x, w); gl_Position = p; }\n",
         "vs"},
        {Stage::Fragment,
         "#version 150\nlayout(packed) uniform Frag { float h[2]; };\nin vec4 c;\nout vec4 o;\n"
         "void main() { o = c * h[1]; }\n",
         "fs"},
    };
    const LinkedProgram p = link_program(s, {{"p", 0}}, Dialect::Desktop);
    ASSERT_EQ(p.iface.blocks.size(), 4u);
    EXPECT_EQ(p.iface.blocks[0].name, "Zeta");
    EXPECT_EQ(p.iface.blocks[1].name, "Alpha");
    EXPECT_EQ(p.iface.blocks[2].name, "Mid");
    EXPECT_EQ(p.iface.blocks[3].name, "Frag");
    EXPECT_EQ(p.iface.blocks[0].size, 16u) << "std430: a float array's stride is 4";
    EXPECT_EQ(p.iface.blocks[1].size, 64u) << "std140: 16";
    EXPECT_EQ(p.iface.blocks[2].size, 16u) << "w packs after the vec3";
    EXPECT_EQ(p.iface.blocks[3].size, 8u);
}

TEST(Frontend, ALinkIsDoneOncePerProcessAndAFailedOneFailsEachTimeWithItsOwnLabels) {
    // link_program keeps what it linked: the driver and the functional GPU
    // link the same program, and must get the same one. Different bindings
    // are a different program. A link error is not kept: each attempt fails
    // again, naming the shaders it was given.
    const std::vector<ShaderSource> s = {
        {Stage::Vertex,
         "attribute vec4 p;\nattribute vec4 q;\nvoid main(){ gl_Position = p + q; }\n", "vs"},
        {Stage::Fragment, "precision mediump float;\nvoid main(){ gl_FragColor = vec4(1.0); }\n",
         "fs"},
    };
    const LinkedProgram a = link_program(s, {{"p", 1}}, Dialect::ES);
    const LinkedProgram b = link_program(s, {{"p", 1}}, Dialect::ES);
    const LinkedProgram c = link_program(s, {{"p", 3}}, Dialect::ES);
    ASSERT_EQ(a.stages.size(), 2u);
    ASSERT_EQ(b.stages.size(), 2u);
    EXPECT_EQ(a.stages[0].spirv, b.stages[0].spirv);
    EXPECT_EQ(a.stages[1].spirv, b.stages[1].spirv);
    auto location = [](const LinkedProgram& l, const std::string& n) {
        for (const auto& at : l.iface.attributes)
            if (at.name == n) return at.location;
        return ~0u;
    };
    EXPECT_EQ(location(a, "p"), 1u);
    EXPECT_EQ(location(b, "p"), 1u);
    EXPECT_EQ(location(c, "p"), 3u) << "other bindings, another program";
    // A fragment shader that does not compile: the link fails.
    const std::string bad_fs =
        "precision mediump float;\nvoid main(){ gl_FragColor = vec4(nope); }\n";
    for (const char* label : {"shader 5", "shader 8"}) {
        const std::vector<ShaderSource> bad = {s[0], {Stage::Fragment, bad_fs, label}};
        try {
            link_program(bad, {}, Dialect::ES);
            ADD_FAILURE() << "linked a fragment shader that does not compile";
        } catch (const Error& e) {
            EXPECT_NE(std::string(e.what()).find(label), std::string::npos) << e.what();
        }
    }
}

TEST(Frontend, AFragmentShaderThatReadsAVaryingTheVertexShaderLacksDoesNotLink) {
    // GLSL ES 3.00 §4.3.4: "Only those fragment inputs statically used
    // (i.e. read) in the fragment shader must be declared as outputs in the
    // vertex shader; declaring superfluous vertex shader outputs is
    // permissible." Static use counts code that never runs (§3.9.1).
    const ShaderSource vs{Stage::Vertex,
                          "attribute vec4 p;\nvarying vec2 uv;\nvarying float extra;\n"
                          "void main(){ uv = p.xy; extra = 1.0; gl_Position = p; }\n",
                          "shader 3"};
    auto fs = [](const std::string& body) {
        return ShaderSource{
            Stage::Fragment,
            "precision mediump float;\nvarying vec2 uv;\nvarying vec4 tint;\n" + body, "shader 4"};
    };
    auto link_error = [&](const ShaderSource& f) -> std::string {
        try {
            link_program({vs, f}, {}, Dialect::ES);
        } catch (const Error& e) {
            return e.what();
        }
        return "";
    };
    // Read in main: the link fails, naming both shaders and the varying.
    std::string m = link_error(fs("void main(){ gl_FragColor = tint * uv.x; }\n"));
    EXPECT_NE(m.find("shader 3 + shader 4"), std::string::npos) << m;
    EXPECT_NE(m.find("reads input 'tint', which the vertex shader does not declare"),
              std::string::npos)
        << m;
    // Read only in a function main never calls: still a static use.
    m = link_error(
        fs("vec4 unused(){ return tint; }\nvoid main(){ gl_FragColor = vec4(uv, 0.0, 1.0); }\n"));
    EXPECT_NE(m.find("'tint'"), std::string::npos) << m;
    // Declared and never read: a superfluous declaration links, and so does
    // a vertex output ('extra') the fragment shader does not declare.
    EXPECT_EQ(link_error(fs("void main(){ gl_FragColor = vec4(uv, 0.0, 1.0); }\n")), "");
    // The same rule in GLSL ES 3.00, with in/out.
    const ShaderSource vs3{
        Stage::Vertex,
        "#version 300 es\nin vec4 p;\nout vec2 uv;\nvoid main(){ uv = p.xy; gl_Position = p; }\n",
        "vs3"};
    const ShaderSource fs3{
        Stage::Fragment,
        "#version 300 es\nprecision mediump float;\nin vec2 uv;\nin vec3 n;\nout vec4 c;\n"
        "void main(){ c = vec4(uv, n.x, 1.0); }\n",
        "fs3"};
    try {
        link_program({vs3, fs3}, {}, Dialect::ES);
        ADD_FAILURE() << "linked a fragment input no vertex output feeds";
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("reads input 'n'"), std::string::npos) << e.what();
    }
}

TEST(Frontend, UniformLocationLookups) {
    std::vector<ShaderSource> s = {
        {Stage::Vertex,
         "uniform vec4 v[4];\nstruct L { vec3 p; float k; };\nuniform L lights[2];\n"
         "void main(){ gl_Position = v[3] + vec4(lights[1].p, lights[0].k); }\n",
         "vs"},
        {Stage::Fragment, "precision mediump float;\nvoid main(){ gl_FragColor = vec4(1.0); }\n",
         "fs"},
    };
    LinkedProgram p = link_program(s, {}, Dialect::ES);
    auto v0 = p.iface.uniform_location("v");
    ASSERT_TRUE(v0);
    EXPECT_EQ(p.iface.uniform_location("v[0]"), v0);
    EXPECT_EQ(p.iface.uniform_location("v[3]"), *v0 + 3);
    EXPECT_FALSE(p.iface.uniform_location("v[4]"));
    EXPECT_TRUE(p.iface.uniform_location("lights[1].p"));
    EXPECT_TRUE(p.iface.uniform_location("lights[0].k"));
    EXPECT_FALSE(p.iface.uniform_location("missing"));
    uint32_t elem = 0;
    const Uniform* u = p.iface.uniform_at(*v0 + 2, &elem);
    ASSERT_NE(u, nullptr);
    EXPECT_EQ(u->name, "v");
    EXPECT_EQ(elem, 2u);
}

// A per-patch array shared by the control and evaluation shaders (GLSL 4.60
// §4.3.4, §4.3.6: "patch out float m[4];" ... "patch in float m[4];") links
// as Mesa links it. glslang alone refuses the pair ("Array sizes must be
// compatible": it resizes the arrays as if they were per-vertex); the
// upgrade declares each such array, in either spelling, as the only member
// of a patch block of its own, and the lowering reads a patch block's
// members as per-patch.
TEST(Upgrade, PerPatchArraysLinkBetweenTheTessellationStages) {
    const std::string vs =
        "#version 450\nlayout(location = 0) in vec4 p;\nvoid main() { gl_Position = p; }\n";
    const std::string tcs =
        "#version 450\nlayout(vertices = 3) out;\npatch out float m[4];\npatch out int[2] k;\n"
        "void main() {\n  for (int i = 0; i < 4; ++i) m[i] = float(i);\n  k[1] = 7;\n"
        "  gl_out[gl_InvocationID].gl_Position = gl_in[gl_InvocationID].gl_Position;\n"
        "  gl_TessLevelOuter[0] = gl_TessLevelOuter[1] = gl_TessLevelOuter[2] = 2.0;\n"
        "  gl_TessLevelInner[0] = 2.0;\n}\n";
    const std::string tes =
        "#version 450\nlayout(triangles) in;\npatch in float m[4];\npatch in int[2] k;\n"
        "out float v;\nvoid main() {\n  v = m[3] + float(k[1]);\n"
        "  gl_Position = gl_TessCoord.x * gl_in[0].gl_Position;\n}\n";
    const std::string fs =
        "#version 450\nin float v;\nlayout(location = 0) out vec4 o;\n"
        "void main() { o = vec4(v); }\n";
    LinkedProgram p;
    ASSERT_NO_THROW(p = link_program({{Stage::Vertex, vs, "vs"},
                                      {Stage::TessControl, tcs, "tcs"},
                                      {Stage::TessEval, tes, "tes"},
                                      {Stage::Fragment, fs, "fs"}},
                                     {{"p", 0}}, Dialect::Desktop));
    const std::string& up = p.stage(Stage::TessEval)->upgraded_source;
    EXPECT_NE(up.find("patch in _gs_patch_m { float m[4]; };"), std::string::npos) << up;
    EXPECT_NE(up.find("patch in _gs_patch_k { int[2]"), std::string::npos) << up;
}

// GL_ARB_gpu_shader5 adds the precise qualifier to GLSL 1.50 (its "New
// Keywords" section), which Mesa compiles; glslang takes it as a keyword
// only from GLSL 4.00 on, so its verdict would move the qualifier as a name.
TEST(Upgrade, AnExtensionsKeywordStaysAKeyword) {
    std::string pre =
        "#extension GL_ARB_gpu_shader5: require\nin vec4 p;\nout vec4 o;\n"
        "void main() { precise float x = p.x * p.y; o = vec4(x); }\n";
    LocationPlan plan;
    plan.outputs = {{"o", 0}};
    Upgraded up = upgrade_glsl(pre, Stage::Fragment, {150, false}, plan, "fs");
    EXPECT_TRUE(up.renamed.empty());
    EXPECT_NE(up.source.find("precise float x"), std::string::npos) << up.source;
}

// EXT_texture_array adds the array sampler types as keywords to GLSL 1.10
// ("sampler1DArray, sampler2DArray, sampler1DArrayShadow and
// sampler2DArrayShadow" are reserved once it is enabled), which glslang does
// not know there: they stay types through the upgrade, and its lookups
// (texture2DArray, shadow2DArray) become the core functions.
TEST(Upgrade, TextureArrayTypesAndFunctionsSurviveTheUpgrade) {
    std::string fs =
        "#extension GL_EXT_texture_array : enable\nuniform sampler2DArray a;\n"
        "uniform sampler2DArrayShadow s;\nvarying vec4 tc;\n"
        "void main() { gl_FragColor = texture2DArray(a, tc.xyz) * shadow2DArray(s, tc); }\n";
    Upgraded up = upgrade_glsl(fs, Stage::Fragment, {110, false}, LocationPlan{}, "fs");
    EXPECT_TRUE(up.renamed.empty()) << up.source;
    EXPECT_NE(up.source.find("uniform sampler2DArrayShadow s;"), std::string::npos) << up.source;
    EXPECT_NE(up.source.find("texture(a, tc.xyz)"), std::string::npos) << up.source;
    // The shadow lookup goes through the depth-texture-mode helper, declared
    // for a 2D array shadow sampler and its (s, t, layer, r) coordinate.
    EXPECT_NE(up.source.find("_gs_shadow2DArray(s, tc, _gs_DepthMode_s)"), std::string::npos)
        << up.source;
    EXPECT_NE(up.source.find("vec4 _gs_shadow2DArray(sampler2DArrayShadow s, vec4 c, int m)"),
              std::string::npos)
        << up.source;
    EXPECT_EQ(up.source.find("GL_EXT_texture_array"), std::string::npos) << up.source;
}

// ARB_shader_texture_lod's gradient lookups, shadow ones included, are
// GLSL 1.30's textureGrad and textureProjGrad.
TEST(Upgrade, ShaderTextureLodGradientsAreTextureGrad) {
    std::string fs =
        "#extension GL_ARB_shader_texture_lod : require\nuniform sampler2DShadow s;\n"
        "uniform sampler2D t;\nvarying vec4 tc;\n"
        "void main() { gl_FragColor = texture2DGradARB(t, tc.xy, dFdx(tc.xy), dFdy(tc.xy)) *\n"
        "    shadow2DGradARB(s, tc.xyz, vec2(0.0), vec2(0.0)); }\n";
    Upgraded up = upgrade_glsl(fs, Stage::Fragment, {110, false}, LocationPlan{}, "fs");
    EXPECT_NE(up.source.find("textureGrad(t, tc.xy"), std::string::npos) << up.source;
    EXPECT_NE(up.source.find("vec4 _gs_shadow2DGradARB(sampler2DShadow s, vec3 c, vec2 dx, vec2 "
                             "dy, int m) { return _gs_depth_mode(textureGrad(s, c, dx, dy), m); }"),
              std::string::npos)
        << up.source;
}

// GL_ARB_uniform_buffer_object (and the other extensions that bring layout
// qualifiers) make "layout" a keyword of GLSL 1.10 too; glslang knows none of
// them there, so the word must not be renamed as a 1.10 identifier.
// ARB_draw_instanced's gl_InstanceIDARB is GLSL 1.40's gl_InstanceID.
TEST(Upgrade, LayoutStaysAKeywordWhereAnExtensionBringsIt) {
    std::string vs =
        "#extension GL_ARB_uniform_buffer_object : require\n"
        "#extension GL_ARB_draw_instanced : require\n"
        "layout(std140) uniform ubo { vec4 c; };\nvarying vec4 col;\n"
        "void main() { col = c * float(gl_InstanceIDARB); gl_Position = gl_Vertex; }\n";
    Upgraded up = upgrade_glsl(vs, Stage::Vertex, {110, false}, LocationPlan{}, "vs");
    EXPECT_NE(up.source.find("layout(std140) uniform ubo"), std::string::npos) << up.source;
    EXPECT_NE(up.source.find("float(gl_InstanceID)"), std::string::npos) << up.source;
    EXPECT_EQ(up.renamed.count("_gs_layout"), 0u);
}

// AMD_vertex_shader_layer and AMD_vertex_shader_viewport_index let a vertex
// shader write gl_Layer and gl_ViewportIndex; glslang knows the same as
// ARB_shader_viewport_layer_array, which the upgrade enables in their place.
TEST(Upgrade, AmdVertexLayerBecomesTheArbViewportLayerArray) {
    std::string vs =
        "#extension GL_AMD_vertex_shader_layer : enable\n"
        "#extension GL_AMD_vertex_shader_viewport_index : enable\nin vec4 p;\nuniform int l;\n"
        "void main() { gl_Position = p; gl_Layer = l; gl_ViewportIndex = l; }\n";
    Upgraded up = upgrade_glsl(vs, Stage::Vertex, {140, false}, LocationPlan{}, "vs");
    EXPECT_EQ(up.source.find("GL_AMD_"), std::string::npos) << up.source;
    const size_t at = up.source.find("#extension GL_ARB_shader_viewport_layer_array : enable");
    EXPECT_NE(at, std::string::npos) << up.source;
    EXPECT_EQ(up.source.find("GL_ARB_shader_viewport_layer_array", at + 40), std::string::npos)
        << "enabled once";
}
