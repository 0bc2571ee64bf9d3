// How shaders make a program, through the driver and the functional GPU:
// several compilation units of one stage linked into one (GL 4.6 §7.3,
// GLSL 4.60 §2.1), which OpenGL ES does not allow (ES 3.2 §7.3).

#include <gtest/gtest.h>

#include "common/error.hpp"
#include "support/gl_scene.hpp"

using namespace gpusim;
using test::Calls;

namespace {

// Two triangles over the whole window, from attribute 0.
void draw_full_window(test::GlScene& s) {
    s.attrib(0, 2, {-1, -1, 1, -1, -1, 1, -1, 1, 1, -1, 1, 1});
    s.draw_arrays(GL_TRIANGLES, 0, 6);
}

void expect_rgba(const func::RGBA& c, float r, float g, float b, float a) {
    EXPECT_EQ(c[0], r);
    EXPECT_EQ(c[1], g);
    EXPECT_EQ(c[2], b);
    EXPECT_EQ(c[3], a);
}

// Shader `sh` of `type` in program `prog`, made separable before its link.
void separable_program(test::GlScene& s, uint32_t sh, uint32_t prog, uint32_t type,
                       const std::string& src) {
    s.call("glCreateShader", {Calls::u(type)}, Calls::u(sh));
    s.call("glShaderSource", {Calls::u(sh), Calls::i(1), Calls::arr(Calls::s(src)), Calls::null()});
    s.call("glCompileShader", {Calls::u(sh)});
    s.call("glCreateProgram", {}, Calls::u(prog));
    s.call("glProgramParameteri",
           {Calls::u(prog), Calls::u(0x8258 /* GL_PROGRAM_SEPARABLE */), Calls::i(1)});
    s.call("glAttachShader", {Calls::u(prog), Calls::u(sh)});
    s.call("glBindAttribLocation", {Calls::u(prog), Calls::u(0), Calls::s("pos")});
    s.call("glLinkProgram", {Calls::u(prog)});
}

}  // namespace

// Piglit's unsized-in-*-interface-block-multiple and interface-blocks-complex-vs-fs do
// this: a stage's main() calls a function another unit defines, and both units write
// (or read) elements of the same output array, whose size the link takes from the
// largest index either unit uses.
TEST(Linking, CompilationUnitsOfOneStageShareFunctionsAndVaryings) {
    test::GlScene s(8, 8, 0, true);
    s.float_target();
    s.program({{GL_VERTEX_SHADER,
                "#version 150\nin vec2 pos;\nout float v[];\nvoid more();\n"
                "void main() { more(); v[0] = 0.25; gl_Position = vec4(pos, 0.0, 1.0); }\n"},
               {GL_VERTEX_SHADER, "#version 150\nout float v[];\nvoid more() { v[1] = 0.5; }\n"},
               {GL_FRAGMENT_SHADER,
                "#version 150\nin float v[2];\nout vec4 o;\nvec4 colour();\n"
                "void main() { o = colour(); }\n"},
               {GL_FRAGMENT_SHADER,
                "#version 150\nin float v[2];\nvec4 colour() { return vec4(v[0], v[1], 1.0, "
                "1.0); }\n"}},
              {{"pos", 0}});
    draw_full_window(s);
    EXPECT_TRUE(s.stats().gl_errors.empty());
    const func::RGBA c = s.pixel(3, 4);
    EXPECT_EQ(c[0], 0.25f);
    EXPECT_EQ(c[1], 0.5f);
    EXPECT_EQ(c[2], 1.0f);
}

TEST(Linking, OpenGlEsTakesOneShaderOfEachStage) {
    test::GlScene s(8, 8);
    try {
        s.program({{GL_VERTEX_SHADER,
                    "#version 300 es\nin vec2 pos;\nvoid f();\n"
                    "void main() { f(); gl_Position = vec4(pos, 0.0, 1.0); }\n"},
                   {GL_VERTEX_SHADER, "#version 300 es\nvoid f() {}\n"},
                   {GL_FRAGMENT_SHADER,
                    "#version 300 es\nprecision mediump float;\nout vec4 o;\nvoid main() { o = "
                    "vec4(1.0); }\n"}},
                  {{"pos", 0}});
        FAIL() << "an ES program of two vertex shaders linked";
    } catch (const Error& e) {
        EXPECT_NE(
            std::string(e.what()).find("more than one vertex shader attached to an OpenGL ES"),
            std::string::npos)
            << e.what();
    }
}

// Piglit's tes-both-input-array-*-index-rd: a program's per-patch outputs take
// locations after its per-vertex ones, so that 31 per-vertex locations and 30
// per-patch ones end at location 61. GL_MAX_TESS_PATCH_COMPONENTS is at least 120
// (30 locations) and so is GL_MAX_TESS_CONTROL_OUTPUT_COMPONENTS: both fit.
TEST(Linking, PerPatchOutputsAfterThePerVertexOnesFitThePatch) {
    test::GlScene s(8, 8, 0, true);
    s.float_target();
    s.program(
        {{GL_VERTEX_SHADER,
          "#version 400\nin vec2 pos;\nvoid main() { gl_Position = vec4(pos, 0.0, 1.0); }\n"},
         {0x8E88 /* GL_TESS_CONTROL_SHADER */,
          "#version 400\nlayout(vertices = 3) out;\nout block { float m[31]; } blk[];\n"
          "patch out float p[30];\nvoid main() {\n"
          "  for (int i = 0; i < 31; ++i) blk[gl_InvocationID].m[i] = float(i);\n"
          "  for (int i = 0; i < 30; ++i) p[i] = float(100 + i);\n"
          "  gl_out[gl_InvocationID].gl_Position = gl_in[gl_InvocationID].gl_Position;\n"
          "  gl_TessLevelOuter = float[4](1.0, 1.0, 1.0, 1.0);\n"
          "  gl_TessLevelInner = float[2](1.0, 1.0);\n}\n"},
         {0x8E87 /* GL_TESS_EVALUATION_SHADER */,
          "#version 400\nlayout(triangles) in;\nin block { float m[31]; } blk[];\n"
          "patch in float p[30];\nout vec4 c;\nvoid main() {\n"
          "  c = vec4(blk[1].m[30] / 64.0, p[29] / 256.0, p[0] / 256.0, 1.0);\n"
          "  gl_Position = gl_in[0].gl_Position * gl_TessCoord.x + gl_in[1].gl_Position * "
          "gl_TessCoord.y + gl_in[2].gl_Position * gl_TessCoord.z;\n}\n"},
         {GL_FRAGMENT_SHADER, "#version 400\nin vec4 c;\nout vec4 o;\nvoid main() { o = c; }\n"}},
        {{"pos", 0}});
    s.call("glPatchParameteri", {Calls::u(0x8E72 /* GL_PATCH_VERTICES */), Calls::i(3)});
    s.attrib(0, 2, {-1, -1, 1, -1, -1, 1, -1, 1, 1, -1, 1, 1});
    s.draw_arrays(0x000E /* GL_PATCHES */, 0, 6);
    EXPECT_TRUE(s.stats().gl_errors.empty());
    const func::RGBA c = s.pixel(3, 4);
    EXPECT_EQ(c[0], 30.0f / 64.0f);
    EXPECT_EQ(c[1], 129.0f / 256.0f);
    EXPECT_EQ(c[2], 100.0f / 256.0f);
}

// Piglit's unroll-do-while-false-loop-only-once: the default block lays out
// uniform float x[4] as std140 does, each element rounded up to 16 bytes
// (GL 4.6 §7.6.2.2, rule 4), which is where the shader reads x[i]; the
// driver's glUniform1fv of x[k] writes there too.
TEST(Linking, DefaultBlockArraysOfScalarsTakeTheShadersStride) {
    test::GlScene s(8, 8);
    s.float_target();
    const uint32_t p =
        s.program("attribute vec2 pos;\nvoid main() { gl_Position = vec4(pos, 0.0, 1.0); }\n",
                  "precision mediump float;\nuniform float x[4];\nvoid main() {\n  float d[4];\n"
                  "  for (int i = 0; i < 4; i++) d[i] = x[i];\n"
                  "  gl_FragColor = vec4(d[0], d[1], d[2], d[3]) / 4.0;\n}\n",
                  {{"pos", 0}});
    for (int k = 0; k < 4; ++k) {
        s.call("glGetUniformLocation", {Calls::u(p), Calls::s("x[" + std::to_string(k) + "]")},
               Calls::i(k));
        s.call("glUniform1fv", {Calls::i(k), Calls::i(1), Calls::floats({float(4 - k)})});
    }
    draw_full_window(s);
    expect_rgba(s.pixel(3, 4), 1.0f, 0.75f, 0.5f, 0.25f);
}

// Component qualifiers (GLSL 4.60 §4.4.1, §4.4.2, ARB_enhanced_layouts): variables share
// a location, each in its components. A vec2 attribute read as components 2-3 of its
// location, a float and a vec3 varying packed in one location, and a float and a vec3
// colour output making one colour (piglit's component-layout/fs-output, vs-attribs-*).
TEST(Linking, ComponentQualifiersShareALocation) {
    test::GlScene s(8, 8, 0, true);
    s.float_target();
    s.program({{GL_VERTEX_SHADER,
                "#version 440\nlayout(location = 0) in vec2 pos;\n"
                "layout(location = 1, component = 2) in vec2 zw;\n"
                "layout(location = 3, component = 0) out float a;\n"
                "layout(location = 3, component = 1) out vec3 bcd;\n"
                "void main() { a = zw.x; bcd = vec3(zw.y, 0.5, 0.25);\n"
                "  gl_Position = vec4(pos, 0.0, 1.0); }\n"},
               {GL_FRAGMENT_SHADER,
                "#version 440\nlayout(location = 3, component = 0) in float a;\n"
                "layout(location = 3, component = 1) in vec3 bcd;\n"
                "layout(location = 0, component = 1) out vec3 gba;\n"
                "layout(location = 0) out float r;\n"
                "void main() { r = a; gba = bcd; }\n"}},
              {});
    s.attrib(0, 2, {-1, -1, 1, -1, -1, 1, -1, 1, 1, -1, 1, 1});
    // Attribute 1: (x, y, 0.125, 0.75): the shader reads z and w.
    std::vector<float> v;
    for (int k = 0; k < 6; ++k) v.insert(v.end(), {9.0f, 9.0f, 0.125f, 0.75f});
    s.attrib(1, 4, v);
    s.draw_arrays(GL_TRIANGLES, 0, 6);
    EXPECT_TRUE(s.stats().gl_errors.empty());
    expect_rgba(s.pixel(3, 4), 0.125f, 0.75f, 0.5f, 0.25f);
}

// Separate shader objects (GL 4.6 §7.4): separable programs of one stage each, bound
// to a pipeline's stages, draw together when no program is in use. Each keeps its own
// uniforms: glProgramUniform* names the program, glUniform* sets the pipeline's active
// program (glActiveShaderProgram). A program that is not separable is refused.
TEST(Linking, ProgramPipelinesDrawTheirStagesWithEachProgramsUniforms) {
    test::GlScene s(8, 8, 0, true);
    s.float_target();
    auto plain_program = [&](uint32_t type, const std::string& src) {
        const uint32_t p = s.program({{type, src}}, {{"pos", 0}});
        s.call("glUseProgram", {Calls::u(0)});
        return p;
    };
    separable_program(s, 50, 51, GL_VERTEX_SHADER,
                      "#version 450\nin vec2 pos;\nuniform vec2 shift;\n"
                      "void main() { gl_Position = vec4(pos + shift, 0.0, 1.0); }\n");
    separable_program(s, 52, 53, GL_FRAGMENT_SHADER,
                      "#version 450\nuniform vec4 colour;\nout vec4 o;\n"
                      "void main() { o = colour; }\n");
    // Not separable: glUseProgramStages refuses it.
    const uint32_t plain = plain_program(
        GL_FRAGMENT_SHADER, "#version 450\nout vec4 o;\nvoid main() { o = vec4(1.0); }\n");
    s.call("glGenProgramPipelines", {Calls::i(1), Calls::arr(Calls::u(7))});
    s.call("glUseProgramStages", {Calls::u(7), Calls::u(GL_FRAGMENT_SHADER_BIT), Calls::u(plain)});
    EXPECT_EQ(s.stats().gl_errors.size(), 1u) << "a program that is not separable";
    s.call("glUseProgramStages", {Calls::u(7), Calls::u(GL_VERTEX_SHADER_BIT), Calls::u(51)});
    s.call("glUseProgramStages", {Calls::u(7), Calls::u(GL_FRAGMENT_SHADER_BIT), Calls::u(53)});
    s.call("glBindProgramPipeline", {Calls::u(7)});
    s.call("glGetUniformLocation", {Calls::u(51), Calls::s("shift")}, Calls::i(3));
    s.call("glProgramUniform2f", {Calls::u(51), Calls::i(3), Calls::f(1.0f), Calls::f(0.0f)});
    s.call("glGetUniformLocation", {Calls::u(53), Calls::s("colour")}, Calls::i(5));
    s.call("glActiveShaderProgram", {Calls::u(7), Calls::u(53)});
    s.call("glUniform4f",
           {Calls::i(5), Calls::f(0.25f), Calls::f(0.5f), Calls::f(0.75f), Calls::f(1.0f)});
    // A full-window quad shifted right by half the window: only the right half.
    draw_full_window(s);
    EXPECT_EQ(s.stats().gl_errors.size(), 1u);
    const func::RGBA right = s.pixel(6, 4), left = s.pixel(1, 4);
    EXPECT_EQ(right[0], 0.25f);
    EXPECT_EQ(right[1], 0.5f);
    EXPECT_EQ(right[2], 0.75f);
    EXPECT_EQ(left[1], 0.0f) << "moved by the vertex program's own uniform";
    // A new value of the fragment program's uniform reaches the next draw.
    s.call("glProgramUniform4f", {Calls::u(53), Calls::i(5), Calls::f(1.0f), Calls::f(0.0f),
                                  Calls::f(0.0f), Calls::f(1.0f)});
    s.draw_arrays(GL_TRIANGLES, 0, 6);
    EXPECT_EQ(s.pixel(6, 4)[0], 1.0f);
    EXPECT_EQ(s.pixel(6, 4)[1], 0.0f);
    // In the next frame another program's uniforms are uploaded first (where
    // the last frame's were); the pipeline's still reach its draw.
    s.swap();
    const uint32_t other = s.program(
        "#version 450\nin vec2 pos;\nvoid main() { gl_Position = vec4(pos, 0.0, 1.0); }\n",
        "#version 450\nuniform vec4 other;\nout vec4 o;\nvoid main() { o = other; }\n",
        {{"pos", 0}});
    s.call("glGetUniformLocation", {Calls::u(other), Calls::s("other")}, Calls::i(9));
    s.call("glUniform4f",
           {Calls::i(9), Calls::f(0.0f), Calls::f(0.0f), Calls::f(1.0f), Calls::f(1.0f)});
    draw_full_window(s);
    s.call("glUseProgram", {Calls::u(0)});
    draw_full_window(s);
    EXPECT_EQ(s.pixel(6, 4)[0], 1.0f) << "the pipeline's colour, not the other program's";
    EXPECT_EQ(s.pixel(6, 4)[2], 0.0f);
    EXPECT_EQ(s.pixel(1, 4)[2], 1.0f) << "the other program's draw, where the pipeline's "
                                         "shifted quad does not reach";
}

// Explicit uniform locations (GLSL 4.60 §4.4.3, GL 4.3's ARB_explicit_uniform_location):
// the application sets layout(location = N) uniforms at N, and an array's elements at
// N + i, without asking glGetUniformLocation (piglit's sso-block-member-layout-location).
TEST(Linking, ExplicitUniformLocationsAreTheApplications) {
    test::GlScene s(8, 8, 0, true);
    s.float_target();
    s.program("#version 430\nin vec2 pos;\nvoid main() { gl_Position = vec4(pos, 0.0, 1.0); }\n",
              "#version 430\nlayout(location = 5) uniform vec2 c;\n"
              "layout(location = 7) uniform float f[2];\nout vec4 o;\n"
              "void main() { o = vec4(c, f[0], f[1]); }\n",
              {{"pos", 0}});
    s.call("glUniform2f", {Calls::i(5), Calls::f(0.25f), Calls::f(0.5f)});
    s.call("glUniform1f", {Calls::i(7), Calls::f(0.75f)});
    s.call("glUniform1f", {Calls::i(8), Calls::f(1.0f)});
    draw_full_window(s);
    EXPECT_TRUE(s.stats().gl_errors.empty());
    expect_rgba(s.pixel(3, 4), 0.25f, 0.5f, 0.75f, 1.0f);
    // A location no uniform has stops the replay, naming it.
    EXPECT_THROW(s.call("glUniform1f", {Calls::i(6), Calls::f(0.0f)}), Error);
}
