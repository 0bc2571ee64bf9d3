// What a real game's frames call beyond the samples the simulator grew up
// on (SuperTuxKart 1.4, traces/programs/supertuxkart), through the driver
// and the functional GPU: buffer textures, one- and two-channel textures
// with swizzles, packed 2_10_10_10 attributes, seamless cube maps and
// std140 blocks that no shader references.

#include <gtest/gtest.h>

#include <cstring>

#include "support/gl_scene.hpp"

using namespace gpusim;
using test::Calls;

namespace {

const char* kQuadVs =
    "#version 320 es\nin vec2 pos;\nvoid main() { gl_Position = vec4(pos, 0.0, 1.0); }\n";

void full_quad(test::GlScene& s) {
    s.attrib(0, 2, {-1, -1, 1, -1, -1, 1, -1, 1, 1, -1, 1, 1});
    s.draw_arrays(GL_TRIANGLES, 0, 6);
}

std::vector<uint8_t> bytes_of(const std::vector<float>& v) {
    std::vector<uint8_t> b(v.size() * 4);
    std::memcpy(b.data(), v.data(), b.size());
    return b;
}

void expect_rgba(const func::RGBA& got, std::array<float, 4> want, const char* what) {
    for (size_t c = 0; c < 4; ++c) EXPECT_NEAR(got[c], want[c], 1e-6) << what << " channel " << c;
}

}  // namespace

TEST(GameFeatures, BufferTexturesReadTheirBufferAsTexels) {
    // GL 4.6 §8.9 / ES 3.2 §8.9: texelFetch(samplerBuffer, i) reads texel i
    // of the buffer's store in the internal format; textureSize is the
    // number of texels (the store's size over the texel's).
    test::GlScene s(4, 4);
    s.float_target();
    s.program(
        kQuadVs,
        "#version 320 es\nprecision highp float;\nuniform highp samplerBuffer tb;\n"
        "out vec4 o;\n"
        "void main() { o = texelFetch(tb, 2) + vec4(0, 0, 0, float(textureSize(tb)) - 4.0); }\n",
        {{"pos", 0}});
    s.call("glGenBuffers", {Calls::i(1), Calls::arr(Calls::u(20))});
    s.call("glBindBuffer", {Calls::u(GL_TEXTURE_BUFFER), Calls::u(20)});
    const std::vector<float> texels = {0,     0,    0,     0,      1, 1, 1, 1,
                                       0.25f, 0.5f, 0.75f, 0.125f, 9, 9, 9, 9};
    s.call("glBufferStorage",
           {Calls::u(GL_TEXTURE_BUFFER), Calls::i(64), Calls::blob(bytes_of(texels)),
            Calls::u(0x0002 /* GL_MAP_WRITE_BIT */)});
    s.call("glGenTextures", {Calls::i(1), Calls::arr(Calls::u(21))});
    s.call("glBindTexture", {Calls::u(GL_TEXTURE_BUFFER), Calls::u(21)});
    s.call("glTexBuffer", {Calls::u(GL_TEXTURE_BUFFER), Calls::u(GL_RGBA32F), Calls::u(20)});
    full_quad(s);
    expect_rgba(s.pixel(1, 1), {0.25f, 0.5f, 0.75f, 0.125f}, "texel 2, 4 texels");
    EXPECT_TRUE(s.stats().gl_errors.empty());
    // glBufferStorage made the store immutable: glBufferData on it is an error.
    s.call("glBufferData",
           {Calls::u(GL_TEXTURE_BUFFER), Calls::i(16), Calls::null(), Calls::u(GL_STATIC_DRAW)});
    EXPECT_EQ(s.stats().gl_errors.size(), 1u);
}

TEST(GameFeatures, RedTexturesAndSwizzles) {
    // GL_R8 reads (r, 0, 0, 1) (Table 8.11's RED: "R, 0, 0, 1"); the
    // swizzle then picks each result (§8.14.4: ZERO, ONE, or a channel).
    test::GlScene s(4, 4);
    s.float_target();
    s.program(kQuadVs,
              "#version 320 es\nprecision highp float;\nuniform sampler2D t;\nout vec4 o;\n"
              "void main() { o = texture(t, vec2(0.5)); }\n",
              {{"pos", 0}});
    s.call("glGenTextures", {Calls::i(1), Calls::arr(Calls::u(30))});
    s.call("glBindTexture", {Calls::u(GL_TEXTURE_2D), Calls::u(30)});
    s.call("glTexImage2D",
           {Calls::u(GL_TEXTURE_2D), Calls::i(0), Calls::u(GL_R8), Calls::i(1), Calls::i(1),
            Calls::i(0), Calls::u(GL_RED), Calls::u(GL_UNSIGNED_BYTE), Calls::blob({51})});
    s.call("glTexParameteri",
           {Calls::u(GL_TEXTURE_2D), Calls::u(GL_TEXTURE_MIN_FILTER), Calls::u(GL_NEAREST)});
    full_quad(s);
    expect_rgba(s.pixel(1, 1), {0.2f, 0, 0, 1}, "R8");
    s.call("glTexParameteriv",
           {Calls::u(GL_TEXTURE_2D), Calls::u(0x8E46 /* SWIZZLE_RGBA */),
            Calls::arr(Calls::i(GL_ZERO), Calls::i(GL_RED), Calls::i(GL_ONE), Calls::i(GL_RED))});
    full_quad(s);
    expect_rgba(s.pixel(1, 1), {0, 0.2f, 1, 0.2f}, "swizzled (ZERO, RED, ONE, RED)");
    s.call("glTexParameteri",
           {Calls::u(GL_TEXTURE_2D), Calls::u(GL_TEXTURE_SWIZZLE_G), Calls::u(GL_ALPHA)});
    full_quad(s);
    expect_rgba(s.pixel(1, 1), {0, 1, 1, 0.2f}, "green from alpha");
    EXPECT_TRUE(s.stats().gl_errors.empty());
}

TEST(GameFeatures, PackedAttributesUnpackTheirFields) {
    // GL 4.6 §10.3.5 and Table 10.5: INT_2_10_10_10_REV holds x, y, z in
    // 10-bit fields from bit 0 and w in the top 2; normalized signed fields
    // are max(c / (2^(b-1) - 1), -1), so w = -1 and -2 both read -1.
    test::GlScene s(4, 4);
    s.float_target();
    s.program(
        "#version 320 es\nin vec2 pos;\nin vec4 n;\nout vec4 v;\n"
        "void main() { v = n; gl_Position = vec4(pos, 0.0, 1.0); }\n",
        "#version 320 es\nprecision highp float;\nin vec4 v;\nout vec4 o;\n"
        "void main() { o = v * 0.5 + 0.5; }\n",
        {{"pos", 0}, {"n", 1}});
    const uint32_t x = 511, y = uint32_t(-511) & 1023, z = 0, w = 3;  // w: 2-bit -1
    const uint32_t word = x | y << 10 | z << 20 | w << 30;
    std::vector<uint8_t> data;
    for (int k = 0; k < 6; ++k)
        for (int b = 0; b < 4; ++b) data.push_back(uint8_t(word >> (8 * b)));
    s.call("glEnableVertexAttribArray", {Calls::u(1)});
    s.call("glVertexAttribPointer", {Calls::u(1), Calls::i(4), Calls::u(GL_INT_2_10_10_10_REV),
                                     Calls::u(1), Calls::i(0), Calls::blob(data)});
    full_quad(s);
    expect_rgba(s.pixel(1, 1), {1, 0, 0.5f, 0}, "(1, -1, 0, -1)");
    // Unsigned and not normalized: the fields' integer values.
    const uint32_t uword = 3u | 2u << 10 | 1u << 20 | 2u << 30;
    data.clear();
    for (int k = 0; k < 6; ++k)
        for (int b = 0; b < 4; ++b) data.push_back(uint8_t(uword >> (8 * b)));
    s.call("glVertexAttribPointer",
           {Calls::u(1), Calls::i(4), Calls::u(GL_UNSIGNED_INT_2_10_10_10_REV), Calls::u(0),
            Calls::i(0), Calls::blob(data)});
    full_quad(s);
    expect_rgba(s.pixel(1, 1), {2, 1.5f, 1, 1.5f}, "(3, 2, 1, 2)");
}

TEST(GameFeatures, CubeMapsFilterAcrossFaceEdges) {
    // GL 4.6 §8.13.1 (GL_TEXTURE_CUBE_MAP_SEAMLESS; always on in OpenGL ES
    // 3): a bilinear footprint that leaves a face takes the adjacent face's
    // texels. Sampling at direction (1, 0, 1), on +X's
    // left edge (s = 0), half the footprint is +Z's.
    test::GlScene s(4, 4);
    s.float_target();
    s.program(kQuadVs,
              "#version 320 es\nprecision highp float;\nuniform samplerCube c;\nout vec4 o;\n"
              "void main() { o = texture(c, vec3(1.0, 0.0, 1.0)); }\n",
              {{"pos", 0}});
    s.call("glGenTextures", {Calls::i(1), Calls::arr(Calls::u(40))});
    s.call("glBindTexture", {Calls::u(GL_TEXTURE_CUBE_MAP), Calls::u(40)});
    const uint8_t colours[6][4] = {{255, 0, 0, 255}, {0, 0, 0, 255},   {0, 0, 0, 255},
                                   {0, 0, 0, 255},   {0, 0, 255, 255}, {0, 0, 0, 255}};
    for (uint32_t f = 0; f < 6; ++f) {
        std::vector<uint8_t> px;
        for (int k = 0; k < 4; ++k) px.insert(px.end(), colours[f], colours[f] + 4);
        s.call("glTexImage2D", {Calls::u(GL_TEXTURE_CUBE_MAP_POSITIVE_X + f), Calls::i(0),
                                Calls::u(GL_RGBA), Calls::i(2), Calls::i(2), Calls::i(0),
                                Calls::u(GL_RGBA), Calls::u(GL_UNSIGNED_BYTE), Calls::blob(px)});
    }
    s.call("glTexParameteri",
           {Calls::u(GL_TEXTURE_CUBE_MAP), Calls::u(GL_TEXTURE_MIN_FILTER), Calls::u(GL_LINEAR)});
    // This context is OpenGL ES 2.0 (no EGL_CONTEXT_CLIENT_VERSION): each
    // face on its own, clamped to its edge.
    full_quad(s);
    expect_rgba(s.pixel(1, 1), {1, 0, 0, 1}, "+X alone");
    s.call("glEnable", {Calls::u(0x884F /* GL_TEXTURE_CUBE_MAP_SEAMLESS */)});
    full_quad(s);
    expect_rgba(s.pixel(1, 1), {0.5f, 0, 0.5f, 1}, "half +X (red), half +Z (blue)");
}

TEST(GameFeatures, AnUnreferencedStd140BlockIsStillActive) {
    // GL 4.6 §7.6.2.2: "All members of a named uniform block declared with
    // a shared or std140 layout qualifier are considered active, even if
    // they are not referenced in any shader in the program. The uniform
    // block itself is also considered active". A trace asks for its index
    // and binds it; nothing it draws changes.
    test::GlScene s(4, 4);
    s.float_target();
    const uint32_t p = s.program(kQuadVs,
                                 "#version 320 es\nprecision highp float;\n"
                                 "layout(std140) uniform Used { vec4 c; };\n"
                                 "layout(std140) uniform Unused { vec4 x; };\nout vec4 o;\n"
                                 "void main() { o = c; }\n",
                                 {{"pos", 0}});
    s.call("glGetUniformBlockIndex", {Calls::u(p), Calls::s("Used")}, Calls::u(0));
    s.call("glGetUniformBlockIndex", {Calls::u(p), Calls::s("Unused")}, Calls::u(1));
    s.call("glUniformBlockBinding", {Calls::u(p), Calls::u(0), Calls::u(3)});
    s.call("glUniformBlockBinding", {Calls::u(p), Calls::u(1), Calls::u(4)});
    s.call("glGenBuffers", {Calls::i(1), Calls::arr(Calls::u(50))});
    s.call("glBindBuffer", {Calls::u(GL_UNIFORM_BUFFER), Calls::u(50)});
    s.call("glBufferData",
           {Calls::u(GL_UNIFORM_BUFFER), Calls::i(16),
            Calls::blob(bytes_of({0.25f, 0.5f, 0.75f, 1})), Calls::u(GL_STATIC_DRAW)});
    s.call("glBindBufferBase", {Calls::u(GL_UNIFORM_BUFFER), Calls::u(3), Calls::u(50)});
    s.call("glBindBufferBase", {Calls::u(GL_UNIFORM_BUFFER), Calls::u(4), Calls::u(50)});
    full_quad(s);
    expect_rgba(s.pixel(1, 1), {0.25f, 0.5f, 0.75f, 1}, "the used block");
    EXPECT_TRUE(s.stats().gl_errors.empty());
}
