// Arrays of samplers indexed at run time, through the driver and the
// functional GPU: GLSL ES 3.20 §4.1.7.1 (and GLSL 4.60 §4.1.7) let an array of
// opaque type be indexed with a dynamically uniform expression; each element
// reads the texture bound to its own unit.

#include <gtest/gtest.h>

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
