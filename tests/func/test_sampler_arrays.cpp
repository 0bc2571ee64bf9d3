// Arrays of samplers and of uniform blocks indexed at run time, through the driver and the
// functional GPU: GLSL ES 3.20 §4.1.7.1 (and GLSL 4.60 §4.1.7) let an array of
// opaque type be indexed with a dynamically uniform expression; each element
// reads the texture bound to its own unit.

#include <gtest/gtest.h>

#include <cstring>

#include "support/gl_scene.hpp"

using namespace gpusim;
using test::Calls;

namespace {

// A 1x1 RGBA8 texture of one colour on unit `unit`.
void solid_texture(test::GlScene& s, uint32_t name, uint32_t unit, std::vector<uint8_t> rgba) {
    s.call("glActiveTexture", {Calls::u(GL_TEXTURE0 + unit)});
    s.call("glGenTextures", {Calls::i(1), Calls::arr(Calls::u(name))});
    s.call("glBindTexture", {Calls::u(GL_TEXTURE_2D), Calls::u(name)});
    s.call("glTexImage2D",
           {Calls::u(GL_TEXTURE_2D), Calls::i(0), Calls::u(GL_RGBA), Calls::i(1), Calls::i(1),
            Calls::i(0), Calls::u(GL_RGBA), Calls::u(GL_UNSIGNED_BYTE), Calls::blob(rgba)});
    s.call("glTexParameteri",
           {Calls::u(GL_TEXTURE_2D), Calls::u(GL_TEXTURE_MIN_FILTER), Calls::u(GL_NEAREST)});
}

// Buffer `name` holding one vec4, bound to uniform buffer binding point `binding`.
void vec4_block(test::GlScene& s, uint32_t name, uint32_t binding, const float (&c)[4]) {
    std::vector<uint8_t> bytes(16, 0);
    std::memcpy(bytes.data(), c, 16);
    s.call("glGenBuffers", {Calls::i(1), Calls::arr(Calls::u(name))});
    s.call("glBindBuffer", {Calls::u(GL_UNIFORM_BUFFER), Calls::u(name)});
    s.call("glBufferData", {Calls::u(GL_UNIFORM_BUFFER), Calls::i(16), Calls::blob(bytes),
                            Calls::u(GL_STATIC_DRAW)});
    s.call("glBindBufferBase", {Calls::u(GL_UNIFORM_BUFFER), Calls::u(binding), Calls::u(name)});
}

}  // namespace

TEST(SamplerArrays, ARunTimeIndexReadsItsElementsUnit) {
    test::GlScene s(8, 8);
    s.float_target();
    const uint32_t p = s.program(
        "#version 320 es\nin vec2 pos;\nvoid main() { gl_Position = vec4(pos, 0.0, 1.0); }\n",
        "#version 320 es\nprecision highp float;\nuniform highp sampler2D tex[3];\n"
        "uniform int which;\nout vec4 o;\n"
        "void main() { o = texture(tex[which], vec2(0.5)) + vec4(textureSize(tex[which], 0), 0, 0)"
        " * 0.0; }\n",
        {{"pos", 0}});
    solid_texture(s, 10, 0, {255, 0, 0, 255});
    solid_texture(s, 11, 1, {0, 255, 0, 255});
    solid_texture(s, 12, 2, {0, 0, 255, 255});
    // tex[k] on unit k; which chooses at run time.
    s.call("glGetUniformLocation", {Calls::u(p), Calls::s("tex")}, Calls::i(0));
    s.call("glUniform1iv",
           {Calls::i(0), Calls::i(3), Calls::arr(Calls::i(0), Calls::i(1), Calls::i(2))});
    s.call("glGetUniformLocation", {Calls::u(p), Calls::s("which")}, Calls::i(5));
    s.attrib(0, 2, {-1, -1, 1, -1, -1, 1, -1, 1, 1, -1, 1, 1});
    for (int which = 0; which < 3; ++which) {
        s.call("glUniform1i", {Calls::i(5), Calls::i(which)});
        s.draw_arrays(GL_TRIANGLES, 0, 6);
        const auto c = s.pixel(3, 4);
        for (int ch = 0; ch < 3; ++ch) EXPECT_EQ(c[size_t(ch)], ch == which ? 1.0f : 0.0f) << which;
    }
    EXPECT_TRUE(s.stats().gl_errors.empty());
}

// Arrays of uniform blocks (GLSL ES 3.20 §4.3.9, GLSL 4.60 §4.3.9): each
// element is a block of its own, "arr[i]" to glGetUniformBlockIndex, bound at
// the array's binding + i (§4.4.5); an index may be chosen at run time.
TEST(SamplerArrays, UniformBlockArraysChooseTheirElementsBuffer) {
    test::GlScene s(8, 8);
    s.float_target();
    const uint32_t p = s.program(
        "#version 320 es\nin vec2 pos;\nvoid main() { gl_Position = vec4(pos, 0.0, 1.0); }\n",
        "#version 320 es\nprecision highp float;\n"
        "layout(std140, binding = 2) uniform Colors { vec4 c; } arr[3];\n"
        "uniform int which;\nout vec4 o;\nvoid main() { o = arr[which].c + arr[1].c * 0.0; }\n",
        {{"pos", 0}});
    // Buffers 20, 21, 22 at binding points 2, 3, 4: red, green, blue.
    for (uint32_t k = 0; k < 3; ++k) {
        const float c[4] = {k == 0 ? 1.0f : 0.0f, k == 1 ? 1.0f : 0.0f, k == 2 ? 1.0f : 0.0f, 1};
        vec4_block(s, 20 + k, 2 + k, c);
    }
    s.call("glGetUniformLocation", {Calls::u(p), Calls::s("which")}, Calls::i(5));
    s.attrib(0, 2, {-1, -1, 1, -1, -1, 1, -1, 1, 1, -1, 1, 1});
    for (int which = 0; which < 3; ++which) {
        s.call("glUniform1i", {Calls::i(5), Calls::i(which)});
        s.draw_arrays(GL_TRIANGLES, 0, 6);
        const auto c = s.pixel(3, 4);
        for (int ch = 0; ch < 3; ++ch) EXPECT_EQ(c[size_t(ch)], ch == which ? 1.0f : 0.0f) << which;
    }
    // Rebinding element 1's block to binding point 4 makes arr[1] blue.
    s.call("glGetUniformBlockIndex", {Calls::u(p), Calls::s("Colors[1]")}, Calls::u(1));
    s.call("glUniformBlockBinding", {Calls::u(p), Calls::u(1), Calls::u(4)});
    s.call("glUniform1i", {Calls::i(5), Calls::i(1)});
    s.draw_arrays(GL_TRIANGLES, 0, 6);
    EXPECT_EQ(s.pixel(3, 4)[2], 1.0f);
    EXPECT_EQ(s.pixel(3, 4)[1], 0.0f);
    EXPECT_TRUE(s.stats().gl_errors.empty());
}

// Samplers in structs and in arrays of arrays (GLSL 4.60 §4.1.7: a struct
// may hold opaque members, and each is a uniform of its own, "s[1].t[0]"):
// the aggregate's samplers take consecutive slots in declaration order,
// those the shader never reads included, so that a run-time index into any
// level of it selects the right one.
TEST(SamplerArrays, SamplersInStructsAndArraysOfArraysKeepTheirUnits) {
    test::GlScene s(8, 8);
    s.float_target();
    const uint32_t p = s.program(
        "#version 320 es\nin vec2 pos;\nvoid main() { gl_Position = vec4(pos, 0.0, 1.0); }\n",
        "#version 320 es\nprecision highp float;\n"
        "struct S { highp sampler2D unused; highp sampler2D t[2]; };\n"
        "uniform S s[2];\n"
        "uniform highp sampler2D g[2][2];\n"
        "uniform int i, j, which;\nout vec4 o;\n"
        "void main() { o = which == 0 ? texture(s[i].t[j], vec2(0.5)) : texture(g[i][j], "
        "vec2(0.5)); }\n",
        {{"pos", 0}});
    // Four colours on units 0-3; s[i].t[j] and g[i][j] on unit 2 i + j, the
    // unused members on unit 7 (nothing bound there).
    const std::vector<std::vector<uint8_t>> colours = {
        {255, 0, 0, 255}, {0, 255, 0, 255}, {0, 0, 255, 255}, {255, 255, 255, 255}};
    for (uint32_t u = 0; u < 4; ++u) solid_texture(s, 10 + u, u, colours[u]);
    int loc = 10;
    for (int a = 0; a < 2; ++a) {
        const std::string base = "s[" + std::to_string(a) + "]";
        s.call("glGetUniformLocation", {Calls::u(p), Calls::s(base + ".unused")}, Calls::i(loc));
        s.call("glUniform1i", {Calls::i(loc++), Calls::i(7)});
        for (int b = 0; b < 2; ++b) {
            const std::string idx = "[" + std::to_string(b) + "]";
            s.call("glGetUniformLocation", {Calls::u(p), Calls::s(base + ".t" + idx)},
                   Calls::i(loc));
            s.call("glUniform1i", {Calls::i(loc++), Calls::i(2 * a + b)});
            s.call("glGetUniformLocation",
                   {Calls::u(p), Calls::s("g[" + std::to_string(a) + "]" + idx)}, Calls::i(loc));
            s.call("glUniform1i", {Calls::i(loc++), Calls::i(2 * a + b)});
        }
    }
    for (const char* n : {"i", "j", "which"})
        s.call("glGetUniformLocation", {Calls::u(p), Calls::s(n)}, Calls::i(loc++));
    const int li = loc - 3, lj = loc - 2, lwhich = loc - 1;
    s.attrib(0, 2, {-1, -1, 1, -1, -1, 1, -1, 1, 1, -1, 1, 1});
    for (int which = 0; which < 2; ++which)
        for (int a = 0; a < 2; ++a)
            for (int b = 0; b < 2; ++b) {
                s.call("glUniform1i", {Calls::i(li), Calls::i(a)});
                s.call("glUniform1i", {Calls::i(lj), Calls::i(b)});
                s.call("glUniform1i", {Calls::i(lwhich), Calls::i(which)});
                s.draw_arrays(GL_TRIANGLES, 0, 6);
                const auto c = s.pixel(3, 4);
                const auto& want = colours[size_t(2 * a + b)];
                for (int ch = 0; ch < 3; ++ch)
                    EXPECT_EQ(c[size_t(ch)], want[size_t(ch)] / 255.0f)
                        << (which ? "g[" : "s[") << a << "][" << b << "] channel " << ch;
            }
    EXPECT_TRUE(s.stats().gl_errors.empty());
}

// An array of arrays of uniform blocks (GLSL 4.60 §4.3.9 with
// ARB_arrays_of_arrays): its elements are blocks "B[i][j]" in row-major
// order, at consecutive bindings from the array's (§4.4.5).
TEST(SamplerArrays, ArraysOfArraysOfBlocksAreRowMajorBlocks) {
    test::GlScene s(8, 8, 0, true);  // desktop GL: ES has no arrays of arrays of blocks
    s.float_target();
    const uint32_t p = s.program(
        "#version 450 core\nin vec2 pos;\nvoid main() { gl_Position = vec4(pos, 0.0, 1.0); }\n",
        "#version 450 core\n"
        "layout(std140, binding = 2) uniform Colors { vec4 c; } arr[2][2];\n"
        "uniform int i, j;\nout vec4 o;\nvoid main() { o = arr[i][j].c; }\n",
        {{"pos", 0}});
    // Buffers 20..23 at binding points 2..5, holding 1, 2, 3, 4 in red.
    for (uint32_t k = 0; k < 4; ++k) {
        const float c[4] = {float(k + 1), 0, 0, 1};
        vec4_block(s, 20 + k, 2 + k, c);
    }
    s.call("glGetUniformLocation", {Calls::u(p), Calls::s("i")}, Calls::i(5));
    s.call("glGetUniformLocation", {Calls::u(p), Calls::s("j")}, Calls::i(6));
    s.attrib(0, 2, {-1, -1, 1, -1, -1, 1, -1, 1, 1, -1, 1, 1});
    for (int a = 0; a < 2; ++a)
        for (int b = 0; b < 2; ++b) {
            s.call("glUniform1i", {Calls::i(5), Calls::i(a)});
            s.call("glUniform1i", {Calls::i(6), Calls::i(b)});
            s.draw_arrays(GL_TRIANGLES, 0, 6);
            EXPECT_EQ(s.pixel(3, 4)[0], float(2 * a + b + 1)) << "arr[" << a << "][" << b << "]";
        }
    EXPECT_TRUE(s.stats().gl_errors.empty());
}
