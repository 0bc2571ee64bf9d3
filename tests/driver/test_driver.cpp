// The GL ES driver on hand-made call sequences: state tracking, the mapping
// of the application's uniform locations to ours, mapped-buffer writes,
// texture uploads and completeness, frames, and unsupported calls.

#include <EGL/egl.h>
#include <GLES2/gl2.h>
#include <GLES2/gl2ext.h>
#include <GLES3/gl32.h>
#include <gtest/gtest.h>

#include <map>

#include <cstring>

#include "common/error.hpp"
#include "common/half.hpp"
#include "driver/gl_driver.hpp"
#include "gcs/registers.hpp"
#include "support/calls.hpp"

using namespace gpusim;
using test::Calls;

namespace {

struct Recorder final : gcs::PacketSink {
    std::vector<gcs::Packet> packets;
    void packet(gcs::Packet&& p) override { packets.push_back(std::move(p)); }

    // The register file after every SET_REGS so far.
    gcs::RegisterFile registers() const {
        gcs::RegisterFile r = gcs::default_registers();
        for (const auto& p : packets)
            if (auto* s = std::get_if<gcs::SetRegsPkt>(&p))
                for (size_t k = 0; k < s->values.size(); ++k) r[s->first + k] = s->values[k];
        return r;
    }
    template <typename T>
    std::vector<const T*> all() const {
        std::vector<const T*> out;
        for (const auto& p : packets)
            if (auto* x = std::get_if<T>(&p)) out.push_back(x);
        return out;
    }
};

const char* kVS = R"(attribute vec4 position;
uniform mat4 m;
uniform vec4 a;
uniform float arr[3];
varying vec4 color;
void main() {
    color = a * (arr[0] + arr[1] + arr[2]);
    gl_Position = m * position;
}
)";
const char* kFS = R"(precision mediump float;
varying vec4 color;
uniform sampler2D tex;
void main() { gl_FragColor = color * texture2D(tex, color.xy); }
)";

// An EGL context on a 64x32 window, a linked program (app name 3) in use.
struct Fixture {
    Recorder rec;
    driver::DriverOptions opts;
    std::unique_ptr<driver::GlDriver> drv;
    Calls c;

    explicit Fixture(bool allow = false, bool desktop = false) {
        opts.allow_unsupported = allow;
        drv = std::make_unique<driver::GlDriver>(rec, opts);
        run(c.make("eglBindAPI", {Calls::u(desktop ? EGL_OPENGL_API : EGL_OPENGL_ES_API)},
                   Calls::u(1)));
        run(c.make("eglCreateWindowSurface",
                   {Calls::ptr(1), Calls::ptr(2), Calls::u(3), Calls::arr()}, Calls::ptr(0x50)));
        run(c.make("eglCreateContext", {Calls::ptr(1), Calls::ptr(2), Calls::null(), Calls::arr()},
                   Calls::ptr(0x60)));
        run(c.make("eglMakeCurrent",
                   {Calls::ptr(1), Calls::ptr(0x50), Calls::ptr(0x50), Calls::ptr(0x60)},
                   Calls::u(1)));
        run(c.make("glViewport", {Calls::i(0), Calls::i(0), Calls::i(64), Calls::i(32)},
                   std::nullopt, trace::Call::Fake));
    }
    void run(const trace::Call& call) { drv->call(call); }
    void program() {
        run(c.make("glCreateShader", {Calls::u(GL_VERTEX_SHADER)}, Calls::u(1)));
        run(c.make("glShaderSource",
                   {Calls::u(1), Calls::i(1), Calls::arr(Calls::s(kVS)), Calls::null()}));
        run(c.make("glCompileShader", {Calls::u(1)}));
        run(c.make("glCreateShader", {Calls::u(GL_FRAGMENT_SHADER)}, Calls::u(2)));
        run(c.make("glShaderSource",
                   {Calls::u(2), Calls::i(1), Calls::arr(Calls::s(kFS)), Calls::null()}));
        run(c.make("glCompileShader", {Calls::u(2)}));
        run(c.make("glCreateProgram", {}, Calls::u(3)));
        run(c.make("glAttachShader", {Calls::u(3), Calls::u(1)}));
        run(c.make("glAttachShader", {Calls::u(3), Calls::u(2)}));
        run(c.make("glBindAttribLocation", {Calls::u(3), Calls::u(0), Calls::s("position")},
                   std::nullopt, trace::Call::Fake));
        run(c.make("glLinkProgram", {Calls::u(3)}));
        run(c.make("glUseProgram", {Calls::u(3)}));
    }
    void vertex_buffer() {
        run(c.make("glGenBuffers", {Calls::i(1), Calls::arr(Calls::u(7))}));
        run(c.make("glBindBuffer", {Calls::u(GL_ARRAY_BUFFER), Calls::u(7)}));
        std::vector<uint8_t> data(3 * 16, 0);
        run(c.make("glBufferData", {Calls::u(GL_ARRAY_BUFFER), Calls::i(48), Calls::blob(data),
                                    Calls::u(GL_STATIC_DRAW)}));
        run(c.make("glEnableVertexAttribArray", {Calls::u(0)}));
        run(c.make("glVertexAttribPointer", {Calls::u(0), Calls::i(4), Calls::u(GL_FLOAT),
                                             Calls::u(0), Calls::i(0), Calls::ptr(0)}));
    }
    void draw() { run(c.make("glDrawArrays", {Calls::u(GL_TRIANGLES), Calls::i(0), Calls::i(3)})); }
    void swap() { run(c.make("eglSwapBuffers", {Calls::ptr(1), Calls::ptr(0x50)}, Calls::u(1))); }
};

float read_f32(const std::vector<uint8_t>& b, size_t off) {
    float f;
    std::memcpy(&f, b.data() + off, 4);
    return f;
}

}  // namespace

TEST(Driver, FixedFunctionStateReachesTheRegisters) {
    Fixture fx;
    fx.program();
    fx.vertex_buffer();
    fx.run(fx.c.make("glEnable", {Calls::u(GL_DEPTH_TEST)}));
    fx.run(fx.c.make("glDepthFunc", {Calls::u(GL_LEQUAL)}));
    fx.run(fx.c.make("glEnable", {Calls::u(GL_BLEND)}));
    fx.run(
        fx.c.make("glBlendFuncSeparate", {Calls::u(GL_SRC_ALPHA), Calls::u(GL_ONE_MINUS_SRC_ALPHA),
                                          Calls::u(GL_ONE), Calls::u(GL_ZERO)}));
    fx.run(fx.c.make("glEnable", {Calls::u(GL_CULL_FACE)}));
    fx.run(fx.c.make("glCullFace", {Calls::u(GL_FRONT)}));
    fx.run(fx.c.make("glColorMask", {Calls::u(1), Calls::u(0), Calls::u(1), Calls::u(0)}));
    fx.run(fx.c.make("glScissor", {Calls::i(1), Calls::i(2), Calls::i(3), Calls::i(4)}));
    fx.run(fx.c.make("glStencilFuncSeparate",
                     {Calls::u(GL_BACK), Calls::u(GL_EQUAL), Calls::i(5), Calls::u(0xf0)}));
    fx.draw();
    auto r = fx.rec.registers();
    using namespace gcs;
    EXPECT_EQ(r[REG_DEPTH_TEST_ENABLE], 1u);
    EXPECT_EQ(r[REG_DEPTH_FUNC], uint32_t(GL_LEQUAL));
    EXPECT_EQ(r[REG_BLEND_ENABLE], 1u);
    EXPECT_EQ(r[REG_BLEND_SRC_RGB], uint32_t(GL_SRC_ALPHA));
    EXPECT_EQ(r[REG_BLEND_DST_RGB], uint32_t(GL_ONE_MINUS_SRC_ALPHA));
    EXPECT_EQ(r[REG_BLEND_SRC_ALPHA], uint32_t(GL_ONE));
    EXPECT_EQ(r[REG_BLEND_DST_ALPHA], uint32_t(GL_ZERO));
    EXPECT_EQ(r[REG_CULL_ENABLE], 1u);
    EXPECT_EQ(r[REG_CULL_FACE], uint32_t(GL_FRONT));
    EXPECT_EQ(r[REG_COLOR_MASK], 0x5u);
    EXPECT_EQ(r[REG_SCISSOR_X], 1u);
    EXPECT_EQ(r[REG_SCISSOR_H], 4u);
    EXPECT_EQ(r[REG_STENCIL_BACK_FUNC], uint32_t(GL_EQUAL));
    EXPECT_EQ(r[REG_STENCIL_BACK_REF], 5u);
    EXPECT_EQ(r[REG_STENCIL_BACK_VALUE_MASK], 0xf0u);
    EXPECT_EQ(r[REG_STENCIL_FRONT_FUNC], uint32_t(GL_ALWAYS));
    // The window surface's size came from apitrace's fake glViewport.
    EXPECT_EQ(r[REG_VIEWPORT_W], 64u);
    EXPECT_EQ(r[REG_VIEWPORT_H], 32u);
    auto rts = fx.rec.all<RenderTargetsPkt>();
    ASSERT_EQ(rts.size(), 1u);
    EXPECT_EQ(rts[0]->color.width, 64u);
    EXPECT_EQ(rts[0]->color.height, 32u);
    EXPECT_EQ(rts[0]->color.format, Format::RGBA8);
    EXPECT_EQ(rts[0]->depth.format, Format::D24S8);
    // Attribute 0 reads the vertex buffer with 16-byte stride.
    EXPECT_EQ(r[REG_ATTRIB_ENABLE_MASK], 1u);
    EXPECT_EQ(r[attrib_reg(0, ATTRIB_STRIDE)], 16u);
    EXPECT_EQ(r[attrib_reg(0, ATTRIB_FORMAT)], uint32_t(GL_FLOAT) | (4u << 16));
    // A second identical draw changes no register.
    size_t before = fx.rec.all<SetRegsPkt>().size();
    fx.draw();
    EXPECT_EQ(fx.rec.all<SetRegsPkt>().size(), before);
    EXPECT_EQ(fx.rec.all<DrawPkt>().size(), 2u);
}

TEST(Driver, UniformLocationsAreMappedByName) {
    Fixture fx;
    fx.program();
    // The capture's (Mesa's) locations differ from ours.
    fx.run(fx.c.make("glGetUniformLocation", {Calls::u(3), Calls::s("a")}, Calls::i(5)));
    fx.run(fx.c.make("glGetUniformLocation", {Calls::u(3), Calls::s("m")}, Calls::i(11)));
    fx.run(fx.c.make("glGetUniformLocation", {Calls::u(3), Calls::s("arr")}, Calls::i(20)));
    fx.run(fx.c.make("glGetUniformLocation", {Calls::u(3), Calls::s("tex")}, Calls::i(2)));
    fx.run(fx.c.make("glGetUniformLocation", {Calls::u(3), Calls::s("not_there")}, Calls::i(-1)));
    fx.run(fx.c.make("glUniform4f",
                     {Calls::i(5), Calls::f(1), Calls::f(2), Calls::f(3), Calls::f(4)}));
    std::vector<float> mat(16);
    for (int k = 0; k < 16; ++k) mat[size_t(k)] = float(k) + 0.5f;
    fx.run(fx.c.make("glUniformMatrix4fv",
                     {Calls::i(11), Calls::i(1), Calls::u(0), Calls::floats(mat)}));
    fx.run(fx.c.make("glUniform1fv", {Calls::i(20), Calls::i(2), Calls::floats({7, 8})}));
    // Element 2 reached as location(arr) + 2, as applications do.
    fx.run(fx.c.make("glUniform1f", {Calls::i(22), Calls::f(9)}));
    fx.run(fx.c.make("glUniform1i", {Calls::i(2), Calls::i(3)}));
    fx.run(fx.c.make("glUniform1f", {Calls::i(-1), Calls::f(100)}));  // ignored, as GL does

    const auto* iface = fx.drv->program_interface(3);
    ASSERT_NE(iface, nullptr);
    const auto& store = *fx.drv->uniform_storage(3);
    auto uni = [&](const std::string& n) -> const shader::Uniform& {
        for (const auto& u : iface->uniforms)
            if (u.name == n) return u;
        throw std::runtime_error("no uniform " + n);
    };
    const auto& a = uni("a");
    EXPECT_EQ(read_f32(store, size_t(a.offset) + 0), 1.0f);
    EXPECT_EQ(read_f32(store, size_t(a.offset) + 12), 4.0f);
    const auto& m = uni("m");
    ASSERT_EQ(m.matrix_stride, 16u);  // a mat4's columns are vec4s under any packing
    for (int col = 0; col < 4; ++col)
        for (int row = 0; row < 4; ++row)
            EXPECT_EQ(read_f32(store, size_t(m.offset) + size_t(col) * 16 + size_t(row) * 4),
                      float(col * 4 + row) + 0.5f);
    const auto& arr = uni("arr");
    ASSERT_EQ(arr.array_size, 3u);
    ASSERT_GE(arr.array_stride, 4u);
    EXPECT_EQ(read_f32(store, size_t(arr.offset)), 7.0f);
    EXPECT_EQ(read_f32(store, size_t(arr.offset) + arr.array_stride), 8.0f);
    EXPECT_EQ(read_f32(store, size_t(arr.offset) + 2 * arr.array_stride), 9.0f);
    const auto& units = *fx.drv->sampler_units(3);
    ASSERT_EQ(units.size(), 1u);
    EXPECT_EQ(units[0], 3);
    EXPECT_TRUE(fx.drv->stats().gl_errors.empty());
}

TEST(Driver, UniformTypeMismatchIsIgnoredLikeGL) {
    Fixture fx;
    fx.program();
    fx.run(fx.c.make("glGetUniformLocation", {Calls::u(3), Calls::s("a")}, Calls::i(0)));
    fx.run(fx.c.make("glUniform1i", {Calls::i(0), Calls::i(7)}));  // a is a vec4
    EXPECT_EQ(fx.drv->stats().gl_errors.size(), 1u);
    const auto* iface = fx.drv->program_interface(3);
    const auto& store = *fx.drv->uniform_storage(3);
    for (const auto& u : iface->uniforms)
        if (u.name == "a") {
            EXPECT_EQ(read_f32(store, size_t(u.offset)), 0.0f);
        }
}

TEST(Driver, MappedBufferWritesLandAtTheirOffset) {
    Fixture fx;
    fx.run(fx.c.make("glGenBuffers", {Calls::i(1), Calls::arr(Calls::u(4))}));
    fx.run(fx.c.make("glBindBuffer", {Calls::u(GL_ARRAY_BUFFER), Calls::u(4)}));
    fx.run(fx.c.make("glBufferData", {Calls::u(GL_ARRAY_BUFFER), Calls::i(64), Calls::null(),
                                      Calls::u(GL_DYNAMIC_DRAW)}));
    fx.run(fx.c.make("glMapBufferOES", {Calls::u(GL_ARRAY_BUFFER), Calls::u(GL_WRITE_ONLY_OES)},
                     Calls::ptr(0x7f0000001000)));
    std::vector<uint8_t> bytes = {1, 2, 3, 4, 5, 6, 7, 8};
    fx.run(fx.c.make("memcpy", {Calls::ptr(0x7f0000001010), Calls::blob(bytes), Calls::u(8)},
                     std::nullopt, trace::Call::Fake));
    fx.run(fx.c.make("glUnmapBufferOES", {Calls::u(GL_ARRAY_BUFFER)}, Calls::u(1)));
    auto contents = fx.drv->buffer_contents(4);
    ASSERT_EQ(contents.size(), 64u);
    for (size_t k = 0; k < 64; ++k)
        EXPECT_EQ(contents[k], k >= 16 && k < 24 ? bytes[k - 16] : 0) << k;
    auto writes = fx.rec.all<gcs::WriteMemPkt>();
    ASSERT_EQ(writes.size(), 1u);
    EXPECT_EQ(writes[0]->data, bytes);
    EXPECT_EQ(writes[0]->client, gcs::Client::Vertex);
    // After the unmap the pointer is no longer a mapping.
    EXPECT_THROW(
        fx.run(fx.c.make("memcpy", {Calls::ptr(0x7f0000001010), Calls::blob(bytes), Calls::u(8)})),
        Error);
}

// The GL registry's aliases (gl.xml's <alias>) are their entry points:
// glGenBuffersARB is glGenBuffers, glMapBufferARB glMapBuffer, and so on.
// A name with no alias and no handler still stops with its name.
TEST(Driver, RegistryAliasesAreTheirEntryPoints) {
    Fixture fx(false, true);
    fx.run(fx.c.make("glActiveTextureARB", {Calls::u(GL_TEXTURE0 + 1)}));
    fx.run(fx.c.make("glGenBuffersARB", {Calls::i(1), Calls::arr(Calls::u(4))}));
    fx.run(fx.c.make("glBindBufferARB", {Calls::u(GL_ARRAY_BUFFER), Calls::u(4)}));
    fx.run(fx.c.make("glBufferDataARB", {Calls::u(GL_ARRAY_BUFFER), Calls::i(32), Calls::null(),
                                         Calls::u(GL_DYNAMIC_DRAW)}));
    fx.run(fx.c.make("glMapBufferARB", {Calls::u(GL_ARRAY_BUFFER), Calls::u(0x88B9)},
                     Calls::ptr(0x7f0000002000)));
    const std::vector<uint8_t> bytes = {9, 8, 7, 6};
    fx.run(fx.c.make("memcpy", {Calls::ptr(0x7f0000002004), Calls::blob(bytes), Calls::u(4)},
                     std::nullopt, trace::Call::Fake));
    fx.run(fx.c.make("glUnmapBufferARB", {Calls::u(GL_ARRAY_BUFFER)}, Calls::u(1)));
    const auto contents = fx.drv->buffer_contents(4);
    ASSERT_EQ(contents.size(), 32u);
    EXPECT_EQ(std::vector<uint8_t>(contents.begin() + 4, contents.begin() + 8), bytes);
    try {
        fx.run(fx.c.make("glFrobnicateEXT", {Calls::u(1)}));
        FAIL() << "expected an error";
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("glFrobnicateEXT is not implemented"),
                  std::string::npos)
            << e.what();
    }
}

// A handler that serves several entry points tells them apart by the entry
// point an alias stands for, not by the name called: glBlendFuncSeparateEXT
// takes four factors, glBlendEquationEXT one mode, glUniform1fARB is a float
// uniform, glDrawArraysInstancedARB draws its instance count and
// glEnableVertexAttribArrayARB enables. Query objects (glGenQueriesARB ...)
// never change a frame and are counted, not replayed.
TEST(Driver, AliasesOfSharedHandlersActAsTheirEntryPoints) {
    Fixture fx;
    fx.program();
    fx.vertex_buffer();
    fx.run(fx.c.make("glDisableVertexAttribArray", {Calls::u(0)}));
    fx.run(fx.c.make("glEnableVertexAttribArrayARB", {Calls::u(0)}));
    fx.run(fx.c.make("glBlendFuncSeparateEXT", {Calls::u(GL_SRC_ALPHA), Calls::u(GL_ONE),
                                                Calls::u(GL_ONE), Calls::u(GL_ZERO)}));
    fx.run(fx.c.make("glBlendEquationEXT", {Calls::u(GL_FUNC_REVERSE_SUBTRACT)}));
    fx.run(fx.c.make("glGetUniformLocation", {Calls::u(3), Calls::s("arr")}, Calls::i(20)));
    fx.run(fx.c.make("glUniform1fARB", {Calls::i(20), Calls::f(6.5f)}));
    fx.run(fx.c.make("glGenQueriesARB", {Calls::i(1), Calls::arr(Calls::u(9))}));
    fx.run(fx.c.make("glBeginQueryARB", {Calls::u(GL_ANY_SAMPLES_PASSED), Calls::u(9)}));
    fx.run(fx.c.make("glDrawArraysInstancedARB",
                     {Calls::u(GL_TRIANGLES), Calls::i(0), Calls::i(3), Calls::i(5)}));
    fx.run(fx.c.make("glEndQueryARB", {Calls::u(GL_ANY_SAMPLES_PASSED)}));
    auto r = fx.rec.registers();
    EXPECT_EQ(r[gcs::REG_BLEND_SRC_RGB], uint32_t(GL_SRC_ALPHA));
    EXPECT_EQ(r[gcs::REG_BLEND_DST_RGB], uint32_t(GL_ONE));
    EXPECT_EQ(r[gcs::REG_BLEND_EQ_RGB], uint32_t(GL_FUNC_REVERSE_SUBTRACT));
    EXPECT_EQ(r[gcs::REG_BLEND_EQ_ALPHA], uint32_t(GL_FUNC_REVERSE_SUBTRACT));
    EXPECT_EQ(r[gcs::REG_ATTRIB_ENABLE_MASK], 1u);
    auto draws = fx.rec.all<gcs::DrawPkt>();
    ASSERT_EQ(draws.size(), 1u);
    EXPECT_EQ(draws[0]->instances, 5u);
    for (const auto& u : fx.drv->program_interface(3)->uniforms) {
        if (u.name == "arr") {
            EXPECT_EQ(read_f32(*fx.drv->uniform_storage(3), size_t(u.offset)), 6.5f);
        }
    }
    EXPECT_TRUE(fx.drv->stats().gl_errors.empty());
    EXPECT_TRUE(fx.drv->stats().unsupported.empty());
}

// GLSL 4.60 §4.4.6: "If the binding qualifier is used with a sampler ...
// the binding is the texture unit" its uniform starts at; array elements
// take consecutive units; glUniform1i still changes them.
TEST(Driver, ASamplerBindingIsItsInitialUnit) {
    Fixture fx(false, true);
    const char* vs =
        "#version 450 core\nlayout(location = 0) in vec4 position;\n"
        "void main() { gl_Position = position; }\n";
    const char* fs =
        "#version 450 core\nlayout(binding = 3) uniform sampler2D a;\n"
        "uniform sampler2D b;\nlayout(binding = 5) uniform sampler2D c[2];\n"
        "out vec4 o;\nvoid main() { o = texture(a, vec2(0.5)) + texture(b, vec2(0.5)) +\n"
        "  texture(c[0], vec2(0.5)) + texture(c[1], vec2(0.5)); }\n";
    fx.run(fx.c.make("glCreateShader", {Calls::u(GL_VERTEX_SHADER)}, Calls::u(1)));
    fx.run(fx.c.make("glShaderSource",
                     {Calls::u(1), Calls::i(1), Calls::arr(Calls::s(vs)), Calls::null()}));
    fx.run(fx.c.make("glCompileShader", {Calls::u(1)}));
    fx.run(fx.c.make("glCreateShader", {Calls::u(GL_FRAGMENT_SHADER)}, Calls::u(2)));
    fx.run(fx.c.make("glShaderSource",
                     {Calls::u(2), Calls::i(1), Calls::arr(Calls::s(fs)), Calls::null()}));
    fx.run(fx.c.make("glCompileShader", {Calls::u(2)}));
    fx.run(fx.c.make("glCreateProgram", {}, Calls::u(3)));
    fx.run(fx.c.make("glAttachShader", {Calls::u(3), Calls::u(1)}));
    fx.run(fx.c.make("glAttachShader", {Calls::u(3), Calls::u(2)}));
    fx.run(fx.c.make("glLinkProgram", {Calls::u(3)}));
    const auto* iface = fx.drv->program_interface(3);
    ASSERT_NE(iface, nullptr);
    std::map<std::string, int32_t> unit;
    const auto& units = *fx.drv->sampler_units(3);
    for (const auto& u : iface->uniforms)
        if (u.is_sampler())
            for (uint32_t e = 0; e < u.array_size; ++e)
                unit[u.name + (u.array_size > 1 ? "[" + std::to_string(e) + "]" : "")] =
                    units[size_t(u.sampler_slot) + e];
    EXPECT_EQ(unit["a"], 3);
    EXPECT_EQ(unit["b"], 0);
    EXPECT_EQ(unit["c[0]"], 5);
    EXPECT_EQ(unit["c[1]"], 6);
    fx.run(fx.c.make("glGetUniformLocation", {Calls::u(3), Calls::s("a")}, Calls::i(0)));
    fx.run(fx.c.make("glUseProgram", {Calls::u(3)}));
    fx.run(fx.c.make("glUniform1i", {Calls::i(0), Calls::i(1)}));
    for (const auto& u : iface->uniforms) {
        if (u.name == "a") {
            EXPECT_EQ((*fx.drv->sampler_units(3))[size_t(u.sampler_slot)], 1);
        }
    }
}

// A trimmed trace (gltrim, apitrace trim) uses the surface, and may use
// the context, of frames it cut away. As glretrace does, the driver makes a
// surface on first use (sized by apitrace's glViewport at make-current)
// and a context the trace never created; a swap of a surface nothing made
// current is still an error that says so.
TEST(Driver, ATrimmedTraceGetsTheSurfaceAndContextItNeverCreated) {
    Recorder rec;
    driver::GlDriver drv(rec, {});
    Calls c;
    drv.call(c.make("eglMakeCurrent",
                    {Calls::ptr(1), Calls::ptr(0x70), Calls::ptr(0x70), Calls::ptr(0x80)},
                    Calls::u(1)));
    drv.call(c.make("glViewport", {Calls::i(0), Calls::i(0), Calls::i(40), Calls::i(20)},
                    std::nullopt, trace::Call::Fake));
    drv.call(c.make("glClearColor", {Calls::f(1), Calls::f(0), Calls::f(0), Calls::f(1)}));
    drv.call(c.make("glClear", {Calls::u(GL_COLOR_BUFFER_BIT)}));
    drv.call(c.make("eglSwapBuffers", {Calls::ptr(1), Calls::ptr(0x70)}, Calls::u(1)));
    EXPECT_EQ(drv.stats().surfaces_made_on_demand, 1u);
    EXPECT_EQ(drv.stats().contexts_made_on_demand, 1u);
    ASSERT_EQ(drv.stats().frames.size(), 1u);
    bool presented = false;
    for (const auto& p : rec.packets)
        if (auto* x = std::get_if<gcs::PresentPkt>(&p)) {
            presented = true;
            EXPECT_EQ(x->color.width, 40u);
            EXPECT_EQ(x->color.height, 20u);
        }
    EXPECT_TRUE(presented);
    EXPECT_TRUE(drv.stats().gl_errors.empty()) << "the clear had a context";
    try {
        drv.call(c.make("eglSwapBuffers", {Calls::ptr(1), Calls::ptr(0x99)}, Calls::u(1)));
        FAIL() << "expected an error";
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("no call made current"), std::string::npos)
            << e.what();
    }
}

TEST(Driver, BufferSubDataAndTextureUploads) {
    Fixture fx;
    fx.run(fx.c.make("glGenBuffers", {Calls::i(1), Calls::arr(Calls::u(9))}));
    fx.run(fx.c.make("glBindBuffer", {Calls::u(GL_ELEMENT_ARRAY_BUFFER), Calls::u(9)}));
    fx.run(fx.c.make("glBufferData",
                     {Calls::u(GL_ELEMENT_ARRAY_BUFFER), Calls::i(8),
                      Calls::blob({0, 0, 0, 0, 0, 0, 0, 0}), Calls::u(GL_STATIC_DRAW)}));
    fx.run(fx.c.make("glBufferSubData", {Calls::u(GL_ELEMENT_ARRAY_BUFFER), Calls::i(2),
                                         Calls::i(2), Calls::blob({9, 9})}));
    EXPECT_EQ(fx.drv->buffer_contents(9), (std::vector<uint8_t>{0, 0, 9, 9, 0, 0, 0, 0}));
    EXPECT_EQ(fx.drv->stats().upload_bytes[size_t(gcs::Client::Index)], 10u);

    // A 3x2 RGB texture with UNPACK_ALIGNMENT 4: rows of 9 bytes padded to 12.
    fx.run(fx.c.make("glGenTextures", {Calls::i(1), Calls::arr(Calls::u(5))}));
    fx.run(fx.c.make("glBindTexture", {Calls::u(GL_TEXTURE_2D), Calls::u(5)}));
    std::vector<uint8_t> px = {1,    2,  3,  4,  5,  6,  7,  8,  9,  0xee, 0xee,
                               0xee, 10, 11, 12, 13, 14, 15, 16, 17, 18};
    fx.run(fx.c.make("glTexImage2D", {Calls::u(GL_TEXTURE_2D), Calls::i(0), Calls::u(GL_RGB),
                                      Calls::i(3), Calls::i(2), Calls::i(0), Calls::u(GL_RGB),
                                      Calls::u(GL_UNSIGNED_BYTE), Calls::blob(px)}));
    auto ws = fx.rec.all<gcs::WriteSurfacePkt>();
    ASSERT_EQ(ws.size(), 1u);
    EXPECT_EQ(ws[0]->dst.format, gcs::Format::RGBX8);
    EXPECT_EQ(ws[0]->w, 3u);
    EXPECT_EQ(ws[0]->h, 2u);
    std::vector<uint8_t> want = {1,  2,  3,  255, 4,  5,  6,  255, 7,  8,  9,  255,
                                 10, 11, 12, 255, 13, 14, 15, 255, 16, 17, 18, 255};
    EXPECT_EQ(ws[0]->data, want);
}

TEST(Driver, CompressedTexturesKeepTheirBlocks) {
    // glCompressedTexImage2D (GL 4.6 §8.7): a 10x6 DXT1 image is 3x2 blocks
    // of 8 bytes, stored as given and written in blocks.
    Fixture fx;
    fx.run(fx.c.make("glGenTextures", {Calls::i(1), Calls::arr(Calls::u(5))}));
    fx.run(fx.c.make("glBindTexture", {Calls::u(GL_TEXTURE_2D), Calls::u(5)}));
    std::vector<uint8_t> blocks(48);
    for (size_t i = 0; i < blocks.size(); ++i) blocks[i] = uint8_t(i);
    auto image = [&](int64_t size, uint32_t format) {
        return fx.c.make("glCompressedTexImage2D",
                         {Calls::u(GL_TEXTURE_2D), Calls::i(0), Calls::u(format), Calls::i(10),
                          Calls::i(6), Calls::i(0), Calls::i(size), Calls::blob(blocks)});
    };
    fx.run(image(48, 0x83F0 /* GL_COMPRESSED_RGB_S3TC_DXT1_EXT */));
    auto ws = fx.rec.all<gcs::WriteSurfacePkt>();
    ASSERT_EQ(ws.size(), 1u);
    EXPECT_EQ(ws[0]->dst.format, gcs::Format::BC1);
    EXPECT_EQ(ws[0]->dst.width, 10u) << "the level's size in texels";
    EXPECT_EQ(ws[0]->w, 3u) << "the write in blocks";
    EXPECT_EQ(ws[0]->h, 2u);
    EXPECT_EQ(ws[0]->data, blocks);
    // A sub-image of whole blocks: the block at (4, 4) of the level.
    std::vector<uint8_t> one(8, 0xab);
    fx.run(fx.c.make("glCompressedTexSubImage2D",
                     {Calls::u(GL_TEXTURE_2D), Calls::i(0), Calls::i(4), Calls::i(4), Calls::i(4),
                      Calls::i(2), Calls::u(0x83F0), Calls::i(8), Calls::blob(one)}));
    ws = fx.rec.all<gcs::WriteSurfacePkt>();
    ASSERT_EQ(ws.size(), 2u);
    EXPECT_EQ(ws[1]->x, 1u);
    EXPECT_EQ(ws[1]->y, 1u);
    EXPECT_EQ(ws[1]->w, 1u);
    // A size that does not match the dimensions is an error naming the call.
    const auto bad = image(40, 0x83F0);
    try {
        fx.run(bad);
        FAIL() << "a 40-byte image of 3x2 blocks was accepted";
    } catch (const Error& e) {
        const std::string m = e.what();
        EXPECT_NE(m.find("call " + std::to_string(bad.no)), std::string::npos) << m;
        EXPECT_NE(m.find("glCompressedTexImage2D"), std::string::npos) << m;
        EXPECT_NE(m.find("imageSize 40"), std::string::npos) << m;
        EXPECT_NE(m.find("48 bytes"), std::string::npos) << m;
    }
    // An unknown compressed format is an error too (FXT1 is not supported).
    try {
        fx.run(image(48, 0x86B0 /* GL_COMPRESSED_RGB_FXT1_3DFX */));
        FAIL() << "an unknown compressed format was accepted";
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("compressed internal format 0x86b0"),
                  std::string::npos)
            << e.what();
    }
    // Compressing on upload (glTexImage2D into a compressed format) is not
    // done: an error, not an uncompressed texture that samples differently.
    std::vector<uint8_t> px(4 * 4 * 4, 1);
    EXPECT_THROW(
        fx.run(fx.c.make("glTexImage2D", {Calls::u(GL_TEXTURE_2D), Calls::i(0), Calls::u(0x83F3),
                                          Calls::i(4), Calls::i(4), Calls::i(0), Calls::u(GL_RGBA),
                                          Calls::u(GL_UNSIGNED_BYTE), Calls::blob(px)})),
        Error);
}

TEST(Driver, ClearBufferClearsOneBufferToItsValue) {
    // GL 4.6 §17.4.3.1: glClearBuffer* clears one buffer to the value given,
    // not to the glClearColor / glClearDepth state.
    Fixture fx;
    fx.run(fx.c.make("glClearBufferfv",
                     {Calls::u(GL_COLOR), Calls::i(0), Calls::floats({0.25f, 0.5f, 0.75f, 1.0f})}));
    fx.run(fx.c.make("glClearBufferfv", {Calls::u(GL_DEPTH), Calls::i(0), Calls::floats({0.5f})}));
    fx.run(fx.c.make("glClearBufferfi",
                     {Calls::u(GL_DEPTH_STENCIL), Calls::i(0), Calls::f(0.25f), Calls::i(7)}));
    const auto cl = fx.rec.all<gcs::ClearPkt>();
    ASSERT_EQ(cl.size(), 3u);
    EXPECT_EQ(cl[0]->mask, uint32_t(GL_COLOR_BUFFER_BIT));
    EXPECT_FLOAT_EQ(cl[0]->color[1], 0.5f);
    EXPECT_EQ(cl[1]->mask, uint32_t(GL_DEPTH_BUFFER_BIT));
    EXPECT_FLOAT_EQ(cl[1]->depth, 0.5f);
    EXPECT_EQ(cl[2]->mask, uint32_t(GL_DEPTH_BUFFER_BIT | GL_STENCIL_BUFFER_BIT));
    EXPECT_FLOAT_EQ(cl[2]->depth, 0.25f);
    EXPECT_EQ(cl[2]->stencil, 7u);
    // An integer colour buffer (there are none) stops with an error.
    EXPECT_THROW(fx.run(fx.c.make("glClearBufferiv", {Calls::u(GL_COLOR), Calls::i(0),
                                                      Calls::arr(Calls::i(1), Calls::i(2),
                                                                 Calls::i(3), Calls::i(4))})),
                 Error);
}

TEST(Driver, QueriesBecomePacketsAndTheirMisuseIsAGlError) {
    // GL 4.6 §4.2: BeginQuery and EndQuery bracket what a query counts, and
    // the errors leave no query behind: a second query of an active target,
    // a name never generated, EndQuery of a target with none active. A
    // readback carries what the capture's GL returned.
    Fixture fx;
    fx.run(fx.c.make("glGenQueries", {Calls::i(2), Calls::arr(Calls::u(5), Calls::u(6))}));
    fx.run(fx.c.make("glBeginQuery", {Calls::u(GL_ANY_SAMPLES_PASSED), Calls::u(5)}));
    fx.run(fx.c.make("glBeginQuery", {Calls::u(GL_ANY_SAMPLES_PASSED), Calls::u(6)}));
    fx.run(fx.c.make("glBeginQuery", {Calls::u(GL_PRIMITIVES_GENERATED), Calls::u(9)}));
    fx.run(fx.c.make("glEndQuery", {Calls::u(GL_ANY_SAMPLES_PASSED)}));
    fx.run(fx.c.make("glEndQuery", {Calls::u(GL_ANY_SAMPLES_PASSED)}));
    fx.run(fx.c.make("glGetQueryObjectuiv",
                     {Calls::u(5), Calls::u(GL_QUERY_RESULT), Calls::arr(Calls::u(1))}));
    fx.run(fx.c.make("glGetQueryObjectuiv",
                     {Calls::u(5), Calls::u(GL_QUERY_RESULT_AVAILABLE), Calls::arr(Calls::u(1))}));
    const auto q = fx.rec.all<gcs::QueryPkt>();
    ASSERT_EQ(q.size(), 3u);
    EXPECT_EQ(q[0]->kind, gcs::QueryPkt::Begin);
    EXPECT_EQ(q[0]->id, 5u);
    EXPECT_EQ(q[0]->target, uint32_t(GL_ANY_SAMPLES_PASSED));
    EXPECT_EQ(q[1]->kind, gcs::QueryPkt::End);
    EXPECT_EQ(q[2]->kind, gcs::QueryPkt::Readback);
    EXPECT_EQ(q[2]->captured, 1u);
    size_t errors = 0;
    for (const auto& [what, n] : fx.drv->stats().gl_errors) errors += n;
    EXPECT_EQ(errors, 3u) << "second begin, unknown name, end of none";
    // A query of vertex stream 1 is beyond the model: it stops, naming the call.
    EXPECT_THROW(fx.run(fx.c.make("glBeginQueryIndexed",
                                  {Calls::u(GL_PRIMITIVES_GENERATED), Calls::u(1), Calls::u(6)})),
                 Error);
}

TEST(Driver, ProgramPointSizeIsDesktopStateAndAlwaysOnInES) {
    // GL 4.6 §14.4: the point size comes from gl_PointSize when
    // GL_PROGRAM_POINT_SIZE is enabled, else from the glPointSize state; ES
    // has no such switch and always takes gl_PointSize.
    auto reg = [](Fixture& fx) {
        fx.run(fx.c.make("glClear", {Calls::u(GL_COLOR_BUFFER_BIT)}));  // sends the state
        return fx.rec.registers()[gcs::REG_PROGRAM_POINT_SIZE];
    };
    Fixture es;
    EXPECT_EQ(reg(es), 1u);
    Fixture off(false, true);
    EXPECT_EQ(reg(off), 0u) << "desktop GL: off until enabled";
    Fixture on(false, true);
    on.run(on.c.make("glEnable", {Calls::u(0x8642 /* GL_PROGRAM_POINT_SIZE */)}));
    EXPECT_EQ(reg(on), 1u);
}

TEST(Driver, PointSizeIsARegisterAndNotPositiveIsAnError) {
    // glPointSize sets the size of points whose program does not write
    // gl_PointSize (GL 4.6 §14.4: the POINT_SIZE register); "If size is less
    // than or equal to zero, an INVALID_VALUE error is generated."
    Fixture fx;
    fx.run(fx.c.make("glPointSize", {Calls::f(4.0f)}));
    fx.run(fx.c.make("glPointSize", {Calls::f(0.0f)}));
    EXPECT_EQ(fx.drv->stats().gl_errors.size(), 1u);
    fx.run(fx.c.make("glClear", {Calls::u(GL_COLOR_BUFFER_BIT)}));
    bool set = false;
    for (const gcs::SetRegsPkt* p : fx.rec.all<gcs::SetRegsPkt>())
        for (size_t k = 0; k < p->values.size(); ++k)
            if (p->first + k == gcs::REG_POINT_SIZE) set = p->values[k] == gcs::f32_bits(4.0f);
    EXPECT_TRUE(set);
}

TEST(Driver, StorageWithoutDataFollowsTheSizedInternalFormat) {
    // glTexImage2D(GL_RGBA16F, ..., GL_RGBA, GL_FLOAT, NULL): no data to
    // convert, so the level is stored as the internal format asks (half
    // floats), not as the client type would be.
    Fixture fx;
    fx.run(fx.c.make("glGenTextures", {Calls::i(1), Calls::arr(Calls::u(5))}));
    fx.run(fx.c.make("glBindTexture", {Calls::u(GL_TEXTURE_2D), Calls::u(5)}));
    fx.run(fx.c.make("glTexImage2D", {Calls::u(GL_TEXTURE_2D), Calls::i(0), Calls::u(GL_RGBA16F),
                                      Calls::i(8), Calls::i(8), Calls::i(0), Calls::u(GL_RGBA),
                                      Calls::u(GL_FLOAT), Calls::null()}));
    fx.run(fx.c.make("glGenFramebuffers", {Calls::i(1), Calls::arr(Calls::u(9))}));
    fx.run(fx.c.make("glBindFramebuffer", {Calls::u(GL_FRAMEBUFFER), Calls::u(9)}));
    fx.run(fx.c.make("glFramebufferTexture2D",
                     {Calls::u(GL_FRAMEBUFFER), Calls::u(GL_COLOR_ATTACHMENT0),
                      Calls::u(GL_TEXTURE_2D), Calls::u(5), Calls::i(0)}));
    fx.run(fx.c.make("glClear", {Calls::u(GL_COLOR_BUFFER_BIT)}));
    const auto rt = fx.rec.all<gcs::RenderTargetsPkt>();
    ASSERT_FALSE(rt.empty());
    EXPECT_EQ(rt.back()->color.format, gcs::Format::RGBA16F);
}

TEST(Driver, SrgbDecodeIsTextureAndSamplerState) {
    // EXT_texture_sRGB_decode: GL_SKIP_DECODE_EXT reads an sRGB texture's
    // stored values; the descriptor carries it.
    Fixture fx;
    fx.program();
    fx.vertex_buffer();
    fx.run(fx.c.make("glGenTextures", {Calls::i(1), Calls::arr(Calls::u(5))}));
    fx.run(fx.c.make("glBindTexture", {Calls::u(GL_TEXTURE_2D), Calls::u(5)}));
    std::vector<uint8_t> px(4 * 4 * 4, 200);
    fx.run(fx.c.make(
        "glTexImage2D",
        {Calls::u(GL_TEXTURE_2D), Calls::i(0), Calls::u(GL_SRGB8_ALPHA8), Calls::i(4), Calls::i(4),
         Calls::i(0), Calls::u(GL_RGBA), Calls::u(GL_UNSIGNED_BYTE), Calls::blob(px)}));
    fx.run(fx.c.make("glTexParameteri", {Calls::u(GL_TEXTURE_2D), Calls::u(GL_TEXTURE_MIN_FILTER),
                                         Calls::u(GL_NEAREST)}));
    fx.draw();
    fx.run(fx.c.make("glTexParameteri",
                     {Calls::u(GL_TEXTURE_2D), Calls::u(0x8A48), Calls::u(0x8A4A)}));
    fx.draw();
    const auto tex = fx.rec.all<gcs::TexturePkt>();
    ASSERT_EQ(tex.size(), 2u);
    EXPECT_EQ(tex[0]->desc.format, gcs::Format::SRGBA8);
    EXPECT_TRUE(tex[0]->desc.srgb_decode);
    EXPECT_FALSE(tex[1]->desc.srgb_decode);
}

TEST(Driver, GenericCompressedFormatsKeepTheirBaseFormat) {
    // GL 4.6 §8.5: a generic compressed internal format becomes a specific
    // compressed format of the GL's choosing, or its base format where none is
    // available; the driver has no compressor, so GL_COMPRESSED_RGBA is RGBA8
    // and GL_COMPRESSED_SRGB_ALPHA is sRGB-encoded RGBA8. sRGB from RGB bytes
    // (which the model would store linear) stops, naming the call.
    Fixture fx;
    fx.run(fx.c.make("glGenTextures", {Calls::i(2), Calls::arr(Calls::u(5), Calls::u(6))}));
    std::vector<uint8_t> px(4 * 4 * 4, 200);
    auto image = [&](uint32_t tex, uint32_t internal, uint32_t format) {
        fx.run(fx.c.make("glBindTexture", {Calls::u(GL_TEXTURE_2D), Calls::u(tex)}));
        fx.run(fx.c.make("glTexImage2D", {Calls::u(GL_TEXTURE_2D), Calls::i(0), Calls::u(internal),
                                          Calls::i(4), Calls::i(4), Calls::i(0), Calls::u(format),
                                          Calls::u(GL_UNSIGNED_BYTE), Calls::blob(px)}));
    };
    image(5, 0x84EE /* GL_COMPRESSED_RGBA */, GL_RGBA);
    image(6, 0x8C49 /* GL_COMPRESSED_SRGB_ALPHA */, GL_RGBA);
    const auto w = fx.rec.all<gcs::WriteSurfacePkt>();
    ASSERT_EQ(w.size(), 2u);
    EXPECT_EQ(w[0]->dst.format, gcs::Format::RGBA8);
    EXPECT_EQ(w[1]->dst.format, gcs::Format::SRGBA8);
    EXPECT_THROW(image(6, 0x8C48 /* GL_COMPRESSED_SRGB */, GL_RGB), Error);
}

TEST(Driver, UploadsConvertIntoTheInternalFormatsStorageAndItsBaseFormat) {
    // GL 4.6 §8.5: the internal format, not the data's format and type,
    // says what is stored. GL_RED bytes into GL_R16F are half floats, and
    // the texture reads (R, 0, 0, 1) through a swizzle; GL 4.6 §8.14.2: the
    // border colour is "interpreted as an RGBA color to match the texture's
    // internal format in a manner consistent with table 8.11", so a GL_ALPHA
    // texture's is (0, 0, 0, A).
    Fixture fx;
    fx.program();
    fx.vertex_buffer();
    fx.run(fx.c.make("glGenTextures", {Calls::i(1), Calls::arr(Calls::u(5))}));
    fx.run(fx.c.make("glBindTexture", {Calls::u(GL_TEXTURE_2D), Calls::u(5)}));
    for (uint32_t pname : {uint32_t(GL_TEXTURE_MIN_FILTER), uint32_t(GL_TEXTURE_MAG_FILTER)})
        fx.run(fx.c.make("glTexParameteri",
                         {Calls::u(GL_TEXTURE_2D), Calls::u(pname), Calls::u(GL_NEAREST)}));
    fx.run(fx.c.make("glTexParameterfv",
                     {Calls::u(GL_TEXTURE_2D), Calls::u(0x1004 /* GL_TEXTURE_BORDER_COLOR */),
                      Calls::arr(Calls::f(0.1f), Calls::f(0.9f), Calls::f(0.5f), Calls::f(0.7f))}));
    std::vector<uint8_t> px(4 * 4, 100);
    auto image = [&](uint32_t internal, uint32_t format, uint32_t type) {
        fx.run(fx.c.make("glTexImage2D", {Calls::u(GL_TEXTURE_2D), Calls::i(0), Calls::u(internal),
                                          Calls::i(4), Calls::i(4), Calls::i(0), Calls::u(format),
                                          Calls::u(type), Calls::blob(px)}));
        fx.draw();
        return *fx.rec.all<gcs::TexturePkt>().back();
    };
    const gcs::TexturePkt r16f = image(GL_R16F, GL_RED, GL_BYTE);
    EXPECT_EQ(r16f.desc.format, gcs::Format::RGBA16F);
    EXPECT_EQ(r16f.desc.swizzle, (std::array<uint8_t, 4>{0, 4, 4, 5}));
    const auto w = fx.rec.all<gcs::WriteSurfacePkt>();
    ASSERT_FALSE(w.empty());
    uint16_t h[4];
    std::memcpy(h, w.back()->data.data(), sizeof h);
    EXPECT_EQ(half_to_float(h[0]), half_to_float(float_to_half(100.0f / 127)));
    EXPECT_EQ(half_to_float(h[3]), 1.0f);
    const gcs::TexturePkt a8 = image(GL_ALPHA, GL_ALPHA, GL_UNSIGNED_BYTE);
    EXPECT_EQ(a8.desc.format, gcs::Format::A8);
    EXPECT_EQ(a8.desc.border, (std::array<float, 4>{0, 0, 0, 0.7f}));
    // The same through the general unpack (a sized format, other data),
    // where the GPU format is the base format and no swizzle is needed.
    const gcs::TexturePkt a4 = image(0x803B /* GL_ALPHA4 */, GL_LUMINANCE, GL_BYTE);
    EXPECT_EQ(a4.desc.format, gcs::Format::A8);
    EXPECT_EQ(a4.desc.swizzle, (std::array<uint8_t, 4>{0, 1, 2, 3}));
    EXPECT_EQ(a4.desc.border, (std::array<float, 4>{0, 0, 0, 0.7f}));
}

TEST(Driver, TextureCompletenessFollowsTheFilter) {
    Fixture fx;
    fx.program();
    fx.vertex_buffer();
    fx.run(fx.c.make("glGenTextures", {Calls::i(1), Calls::arr(Calls::u(5))}));
    fx.run(fx.c.make("glBindTexture", {Calls::u(GL_TEXTURE_2D), Calls::u(5)}));
    std::vector<uint8_t> px(4 * 4 * 4, 200);
    fx.run(fx.c.make("glTexImage2D", {Calls::u(GL_TEXTURE_2D), Calls::i(0), Calls::u(GL_RGBA),
                                      Calls::i(4), Calls::i(4), Calls::i(0), Calls::u(GL_RGBA),
                                      Calls::u(GL_UNSIGNED_BYTE), Calls::blob(px)}));
    // The default minification filter uses mipmaps, which are missing.
    fx.draw();
    auto tex = fx.rec.all<gcs::TexturePkt>();
    ASSERT_EQ(tex.size(), 1u);
    EXPECT_FALSE(tex[0]->desc.complete);
    fx.run(fx.c.make("glGenerateMipmap", {Calls::u(GL_TEXTURE_2D)}));
    auto gm = fx.rec.all<gcs::GenerateMipmapPkt>();
    ASSERT_EQ(gm.size(), 1u);
    EXPECT_EQ(gm[0]->desc.levels, 3u);  // 4x4, 2x2, 1x1
    fx.draw();
    tex = fx.rec.all<gcs::TexturePkt>();
    ASSERT_EQ(tex.size(), 2u);
    EXPECT_TRUE(tex[1]->desc.complete);
    EXPECT_EQ(tex[1]->desc.levels, 3u);
    EXPECT_NE(tex[1]->desc.address[2][0], 0u);
    // A non-mipmap filter needs the base level only.
    fx.run(fx.c.make("glTexParameteri", {Calls::u(GL_TEXTURE_2D), Calls::u(GL_TEXTURE_MIN_FILTER),
                                         Calls::u(GL_LINEAR)}));
    fx.draw();
    tex = fx.rec.all<gcs::TexturePkt>();
    ASSERT_EQ(tex.size(), 3u);
    EXPECT_TRUE(tex[2]->desc.complete);
    EXPECT_EQ(tex[2]->desc.min_filter, uint32_t(GL_LINEAR));
}

TEST(Driver, FramesEndAtSwapBuffers) {
    Fixture fx;
    fx.program();
    fx.vertex_buffer();
    fx.run(fx.c.make("glClear", {Calls::u(GL_COLOR_BUFFER_BIT)}));
    fx.draw();
    fx.draw();
    fx.swap();
    fx.draw();
    fx.swap();
    const auto& st = fx.drv->stats();
    ASSERT_EQ(st.frames.size(), 2u);
    EXPECT_EQ(st.frames[0].draws, 2u);
    EXPECT_EQ(st.frames[0].clears, 1u);
    EXPECT_EQ(st.frames[0].primitives, 2u);
    EXPECT_EQ(st.frames[1].draws, 1u);
    auto pres = fx.rec.all<gcs::PresentPkt>();
    ASSERT_EQ(pres.size(), 2u);
    EXPECT_EQ(pres[0]->frame, 0u);
    EXPECT_EQ(pres[1]->frame, 1u);
    EXPECT_EQ(pres[1]->color.width, 64u);
}

TEST(Driver, ClientArraysAndIndicesAreUploaded) {
    Fixture fx;
    fx.program();
    std::vector<uint8_t> verts(3 * 16, 1);
    fx.run(fx.c.make("glEnableVertexAttribArray", {Calls::u(0)}));
    fx.run(fx.c.make("glVertexAttribPointer",
                     {Calls::u(0), Calls::i(4), Calls::u(GL_FLOAT), Calls::u(0), Calls::i(0),
                      Calls::blob(verts)},
                     std::nullopt, trace::Call::Fake));
    fx.run(fx.c.make("glDrawElements",
                     {Calls::u(GL_TRIANGLES), Calls::i(3), Calls::u(GL_UNSIGNED_SHORT),
                      Calls::blob({0, 0, 1, 0, 2, 0})}));
    auto draws = fx.rec.all<gcs::DrawPkt>();
    ASSERT_EQ(draws.size(), 1u);
    EXPECT_EQ(draws[0]->index_size, 2u);
    EXPECT_NE(draws[0]->index_address, 0u);
    const auto& st = fx.drv->stats();
    EXPECT_EQ(st.upload_bytes[size_t(gcs::Client::Index)], 6u);
    EXPECT_EQ(st.upload_bytes[size_t(gcs::Client::Vertex)], 48u);
    // Index 3 would read past the 48 bytes apitrace captured.
    EXPECT_THROW(fx.run(fx.c.make("glDrawElements",
                                  {Calls::u(GL_TRIANGLES), Calls::i(3), Calls::u(GL_UNSIGNED_SHORT),
                                   Calls::blob({0, 0, 1, 0, 3, 0})})),
                 Error);
}

TEST(Driver, UnsupportedCallStopsWithItsNumberAndArguments) {
    Fixture fx;
    fx.run(fx.c.make("glGetIntegerv",
                     {Calls::u(GL_VIEWPORT), Calls::arr(Calls::i(0))}));  // harmless query
    auto call = fx.c.make("glDrawBuffersFOO", {Calls::i(2), Calls::arr(Calls::u(1), Calls::u(2))});
    try {
        fx.run(call);
        FAIL() << "an unsupported call was accepted";
    } catch (const Error& e) {
        std::string m = e.what();
        EXPECT_NE(m.find("call " + std::to_string(call.no)), std::string::npos) << m;
        EXPECT_NE(m.find("glDrawBuffersFOO(a0 = 2, a1 = {1, 2})"), std::string::npos) << m;
        EXPECT_NE(m.find("--allow-unsupported"), std::string::npos) << m;
    }
    Fixture lenient(true);
    auto call2 = lenient.c.make("glDrawBuffersFOO", {Calls::i(1)});
    lenient.run(call2);
    lenient.run(call2);
    const auto& u = lenient.drv->stats().unsupported;
    ASSERT_EQ(u.count("glDrawBuffersFOO"), 1u);
    EXPECT_EQ(u.at("glDrawBuffersFOO").count, 2u);
    EXPECT_EQ(u.at("glDrawBuffersFOO").first_call, call2.no);
}

TEST(Driver, ShaderCompileErrorNamesTheShaderAndLine) {
    Fixture fx;
    fx.run(fx.c.make("glCreateShader", {Calls::u(GL_FRAGMENT_SHADER)}, Calls::u(8)));
    fx.run(fx.c.make(
        "glShaderSource",
        {Calls::u(8), Calls::i(1),
         Calls::arr(Calls::s(
             "precision mediump float;\nvoid main() {\n  gl_FragColor = undefined_thing;\n}\n")),
         Calls::null()}));
    try {
        fx.run(fx.c.make("glCompileShader", {Calls::u(8)}));
        FAIL() << "a broken shader compiled";
    } catch (const Error& e) {
        std::string m = e.what();
        EXPECT_NE(m.find("shader 8 (fragment shader) line 3"), std::string::npos) << m;
        EXPECT_NE(m.find("undefined_thing"), std::string::npos) << m;
    }
}

// ---- The OpenGL 4.5 core path (issue 7) --------------------------------------

namespace {

constexpr uint32_t kUniformBuffer = 0x8A11, kTessControl = 0x8E88, kTessEval = 0x8E87,
                   kPatches = 0x000E, kPatchVertices = 0x8E72, kRgba32f = 0x8814;

// A desktop context with program 3: vertex, tessellation control and
// evaluation, and fragment shaders; a std140 block "Scene" and a sampler.
struct Gl4 : Fixture {
    Gl4() : Fixture(false, true) {}
    void shader(uint32_t n, uint32_t type, const std::string& src) {
        run(c.make("glCreateShader", {Calls::u(type)}, Calls::u(n)));
        run(c.make("glShaderSource",
                   {Calls::u(n), Calls::i(1), Calls::arr(Calls::s(src)), Calls::null()}));
        run(c.make("glCompileShader", {Calls::u(n)}));
        run(c.make("glAttachShader", {Calls::u(3), Calls::u(n)}));
    }
    void tess_program() {
        const std::string block = "layout(std140) uniform Scene { mat4 mvp; vec4 tint; };\n";
        run(c.make("glCreateProgram", {}, Calls::u(3)));
        shader(1, GL_VERTEX_SHADER,
               "#version 450 core\nlayout(location = 0) in vec2 p;\nout vec2 vp;\nvoid main() { vp "
               "= p; }\n");
        shader(
            2, kTessControl,
            "#version 450 core\nlayout(vertices = 3) out;\nin vec2 vp[];\nout vec2 tp[];\n"
            "void main() { tp[gl_InvocationID] = vp[gl_InvocationID]; gl_TessLevelOuter[0] = 2.0;\n"
            "  gl_TessLevelOuter[1] = 2.0; gl_TessLevelOuter[2] = 2.0; gl_TessLevelInner[0] = 2.0; "
            "}\n");
        shader(4, kTessEval,
               "#version 450 core\nlayout(triangles) in;\n" + block +
                   "in vec2 tp[];\nvoid main() { vec2 q = tp[0] * gl_TessCoord.x + tp[1] * "
                   "gl_TessCoord.y + "
                   "tp[2] * gl_TessCoord.z;\n  gl_Position = mvp * vec4(q, 0.0, 1.0); }\n");
        shader(5, GL_FRAGMENT_SHADER,
               "#version 450 core\n" + block +
                   "uniform sampler2D t;\nout vec4 o;\n"
                   "void main() { o = tint * texture(t, vec2(0.5)); }\n");
        run(c.make("glLinkProgram", {Calls::u(3)}));
        run(c.make("glUseProgram", {Calls::u(3)}));
    }
};

}  // namespace

TEST(DriverGl4, VertexArrayObjectsKeepTheirOwnAttributesAndElementBuffer) {
    Gl4 fx;
    fx.tess_program();
    fx.run(fx.c.make("glGenVertexArrays", {Calls::i(2), Calls::arr(Calls::u(1), Calls::u(2))}));
    fx.run(fx.c.make("glGenBuffers", {Calls::i(2), Calls::arr(Calls::u(7), Calls::u(8))}));
    fx.run(fx.c.make("glBindVertexArray", {Calls::u(1)}));
    fx.run(fx.c.make("glBindBuffer", {Calls::u(GL_ARRAY_BUFFER), Calls::u(7)}));
    fx.run(fx.c.make("glBufferData",
                     {Calls::u(GL_ARRAY_BUFFER), Calls::i(24),
                      Calls::blob(std::vector<uint8_t>(24)), Calls::u(GL_STATIC_DRAW)}));
    fx.run(fx.c.make("glVertexAttribPointer", {Calls::u(0), Calls::i(2), Calls::u(GL_FLOAT),
                                               Calls::u(0), Calls::i(8), Calls::ptr(0)}));
    fx.run(fx.c.make("glEnableVertexAttribArray", {Calls::u(0)}));
    fx.run(fx.c.make("glBindVertexArray", {Calls::u(2)}));
    fx.run(fx.c.make("glBindBuffer", {Calls::u(GL_ARRAY_BUFFER), Calls::u(8)}));
    fx.run(fx.c.make("glBufferData",
                     {Calls::u(GL_ARRAY_BUFFER), Calls::i(48),
                      Calls::blob(std::vector<uint8_t>(48)), Calls::u(GL_STATIC_DRAW)}));
    fx.run(fx.c.make("glVertexAttribPointer", {Calls::u(0), Calls::i(4), Calls::u(GL_FLOAT),
                                               Calls::u(0), Calls::i(16), Calls::ptr(0)}));
    fx.run(fx.c.make("glEnableVertexAttribArray", {Calls::u(0)}));
    fx.run(fx.c.make("glPatchParameteri", {Calls::u(kPatchVertices), Calls::i(3)}));
    fx.run(fx.c.make("glDrawArrays", {Calls::u(kPatches), Calls::i(0), Calls::i(3)}));
    auto r = fx.rec.registers();
    using namespace gcs;
    EXPECT_EQ(r[attrib_reg(0, ATTRIB_STRIDE)], 16u) << "object 2's array";
    EXPECT_EQ(r[attrib_reg(0, ATTRIB_FORMAT)] >> 16 & 7, 4u);
    EXPECT_EQ(r[REG_PATCH_VERTICES], 3u);
    fx.run(fx.c.make("glBindVertexArray", {Calls::u(1)}));
    fx.run(fx.c.make("glDrawArrays", {Calls::u(kPatches), Calls::i(0), Calls::i(3)}));
    r = fx.rec.registers();
    EXPECT_EQ(r[attrib_reg(0, ATTRIB_STRIDE)], 8u) << "back to object 1's array";
    EXPECT_EQ(r[attrib_reg(0, ATTRIB_FORMAT)] >> 16 & 7, 2u);
    ASSERT_EQ(fx.rec.all<gcs::DrawPkt>().size(), 2u);
    EXPECT_EQ(fx.rec.all<gcs::DrawPkt>()[1]->mode, kPatches);
}

// GL 4.6 §10.1.15: glPatchParameterfv sets the default levels, four outer
// and two inner, that a patch takes when no tessellation control shader is
// active; desktop GL links a program without one (§11.2.2), ES 3.2 (§7.3)
// does not.
TEST(DriverGl4, DefaultPatchLevelsAreRegistersAndAProgramMayLackAControlShader) {
    constexpr uint32_t kDefaultInner = 0x8E73, kDefaultOuter = 0x8E74;
    auto link = [](Fixture& fx, const std::string& version) {
        fx.run(fx.c.make("glCreateProgram", {}, Calls::u(3)));
        auto shader = [&](uint32_t n, uint32_t type, const std::string& src) {
            fx.run(fx.c.make("glCreateShader", {Calls::u(type)}, Calls::u(n)));
            fx.run(fx.c.make(
                "glShaderSource",
                {Calls::u(n), Calls::i(1), Calls::arr(Calls::s(version + src)), Calls::null()}));
            fx.run(fx.c.make("glCompileShader", {Calls::u(n)}));
            fx.run(fx.c.make("glAttachShader", {Calls::u(3), Calls::u(n)}));
        };
        shader(1, GL_VERTEX_SHADER, "in vec4 p;\nvoid main() { gl_Position = p; }\n");
        shader(4, kTessEval,
               "layout(triangles) in;\nvoid main() { gl_Position = gl_in[0].gl_Position * "
               "gl_TessCoord.x + gl_in[1].gl_Position * gl_TessCoord.y + gl_in[2].gl_Position * "
               "gl_TessCoord.z; }\n");
        shader(5, GL_FRAGMENT_SHADER,
               "precision mediump float;\nout vec4 o;\nvoid main() { o = vec4(1.0); }\n");
        fx.run(fx.c.make("glLinkProgram", {Calls::u(3)}));
    };
    Gl4 fx;
    link(fx, "#version 450 core\n");
    EXPECT_TRUE(fx.drv->stats().gl_errors.empty());
    fx.run(fx.c.make("glUseProgram", {Calls::u(3)}));
    fx.run(fx.c.make(
        "glPatchParameterfv",
        {Calls::u(kDefaultOuter), Calls::arr(Calls::f(2), Calls::f(3), Calls::f(4), Calls::f(5))}));
    fx.run(fx.c.make("glPatchParameterfv",
                     {Calls::u(kDefaultInner), Calls::arr(Calls::f(6), Calls::f(7))}));
    fx.run(fx.c.make("glPatchParameterfv", {Calls::u(kPatchVertices), Calls::arr(Calls::f(1))}));
    EXPECT_EQ(fx.drv->stats().gl_errors.size(), 1u) << "GL_PATCH_VERTICES takes glPatchParameteri";
    fx.run(fx.c.make("glDrawArrays", {Calls::u(kPatches), Calls::i(0), Calls::i(3)}));
    ASSERT_EQ(fx.rec.all<gcs::DrawPkt>().size(), 1u);
    const auto r = fx.rec.registers();
    using namespace gcs;
    for (uint32_t k = 0; k < 4; ++k)
        EXPECT_EQ(bits_f32(r[REG_PATCH_DEFAULT_OUTER + k]), float(2 + k));
    EXPECT_EQ(bits_f32(r[REG_PATCH_DEFAULT_INNER]), 6.0f);
    EXPECT_EQ(bits_f32(r[REG_PATCH_DEFAULT_INNER + 1]), 7.0f);
    EXPECT_EQ(default_registers()[REG_PATCH_DEFAULT_OUTER], f32_bits(1.0f)) << "§10.1.15: 1.0";

    Fixture es;
    link(es, "#version 320 es\n");
    ASSERT_EQ(es.drv->stats().gl_errors.size(), 1u);
    EXPECT_NE(es.drv->stats().gl_errors.begin()->first.find("ES 3.2 §7.3"), std::string::npos);
}

TEST(DriverGl4, UniformBlocksReadTheBufferRangeBoundToTheirBinding) {
    Gl4 fx;
    fx.tess_program();
    const auto* iface = fx.drv->program_interface(3);
    ASSERT_NE(iface, nullptr);
    ASSERT_EQ(iface->blocks.size(), 1u);
    EXPECT_EQ(iface->blocks[0].name, "Scene");
    EXPECT_EQ(iface->blocks[0].size, 80u) << "std140: a mat4 and a vec4";
    // The capture's block index (Mesa's) is 0; bind the block to point 5.
    fx.run(fx.c.make("glGetUniformBlockIndex", {Calls::u(3), Calls::s("Scene")}, Calls::u(0)));
    fx.run(fx.c.make("glUniformBlockBinding", {Calls::u(3), Calls::u(0), Calls::u(5)}));
    fx.run(fx.c.make("glGenBuffers", {Calls::i(2), Calls::arr(Calls::u(7), Calls::u(9))}));
    fx.run(fx.c.make("glBindBuffer", {Calls::u(kUniformBuffer), Calls::u(9)}));
    fx.run(fx.c.make("glBufferData", {Calls::u(kUniformBuffer), Calls::i(512), Calls::null(),
                                      Calls::u(GL_DYNAMIC_DRAW)}));
    fx.run(fx.c.make("glBindBufferRange", {Calls::u(kUniformBuffer), Calls::u(5), Calls::u(9),
                                           Calls::i(256), Calls::i(80)}));
    fx.run(fx.c.make("glBufferSubData", {Calls::u(kUniformBuffer), Calls::i(256), Calls::i(4),
                                         Calls::blob({1, 2, 3, 4})}));
    EXPECT_EQ(fx.drv->stats().upload_bytes[size_t(gcs::Client::Uniform)], 4u)
        << "uniform buffer bytes count as uniform traffic";
    fx.run(fx.c.make("glBindBuffer", {Calls::u(GL_ARRAY_BUFFER), Calls::u(7)}));
    fx.run(fx.c.make("glBufferData",
                     {Calls::u(GL_ARRAY_BUFFER), Calls::i(24),
                      Calls::blob(std::vector<uint8_t>(24)), Calls::u(GL_STATIC_DRAW)}));
    fx.run(fx.c.make("glVertexAttribPointer", {Calls::u(0), Calls::i(2), Calls::u(GL_FLOAT),
                                               Calls::u(0), Calls::i(0), Calls::ptr(0)}));
    fx.run(fx.c.make("glEnableVertexAttribArray", {Calls::u(0)}));
    fx.run(fx.c.make("glDrawArrays", {Calls::u(kPatches), Calls::i(0), Calls::i(3)}));
    const auto r = fx.rec.registers();
    using namespace gcs;
    const uint64_t at = uint64_t(r[ubo_reg(0, UBO_ADDR_LO)]) | uint64_t(r[ubo_reg(0, UBO_ADDR_HI)])
                                                                   << 32;
    EXPECT_EQ(r[ubo_reg(0, UBO_SIZE)], 80u);
    // The range starts 256 bytes into the buffer: the sub-data write went there.
    bool found = false;
    for (const auto* w : fx.rec.all<gcs::WriteMemPkt>())
        if (w->data == std::vector<uint8_t>{1, 2, 3, 4}) {
            found = true;
            EXPECT_EQ(w->address, at);
            EXPECT_EQ(w->client, gcs::Client::Uniform);
        }
    EXPECT_TRUE(found);
    EXPECT_EQ(r[ubo_reg(1, UBO_SIZE)], 0u) << "the program has one block";
    // A block index the capture never asked for is a clear error, not a guess.
    try {
        fx.run(fx.c.make("glUniformBlockBinding", {Calls::u(3), Calls::u(4), Calls::u(1)}));
        FAIL() << "expected an error";
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("glGetUniformBlockIndex"), std::string::npos)
            << e.what();
    }
}

TEST(DriverGl4, SamplerObjectsOverrideTheTexturesSamplingState) {
    Gl4 fx;
    fx.tess_program();
    fx.run(fx.c.make("glGenTextures", {Calls::i(1), Calls::arr(Calls::u(5))}));
    fx.run(fx.c.make("glBindTexture", {Calls::u(GL_TEXTURE_2D), Calls::u(5)}));
    fx.run(fx.c.make("glTexStorage2D", {Calls::u(GL_TEXTURE_2D), Calls::i(3), Calls::u(kRgba32f),
                                        Calls::i(4), Calls::i(4)}));
    std::vector<uint8_t> px(4 * 4 * 16, 0);
    fx.run(fx.c.make("glTexSubImage2D",
                     {Calls::u(GL_TEXTURE_2D), Calls::i(0), Calls::i(0), Calls::i(0), Calls::i(4),
                      Calls::i(4), Calls::u(GL_RGBA), Calls::u(GL_FLOAT), Calls::blob(px)}));
    fx.run(fx.c.make("glGenSamplers", {Calls::i(1), Calls::arr(Calls::u(2))}));
    fx.run(fx.c.make("glSamplerParameteri",
                     {Calls::u(2), Calls::u(GL_TEXTURE_MIN_FILTER), Calls::i(GL_NEAREST)}));
    fx.run(fx.c.make("glSamplerParameteri",
                     {Calls::u(2), Calls::u(GL_TEXTURE_WRAP_S), Calls::i(GL_CLAMP_TO_EDGE)}));
    fx.run(fx.c.make("glGenBuffers", {Calls::i(1), Calls::arr(Calls::u(7))}));
    fx.run(fx.c.make("glBindBuffer", {Calls::u(GL_ARRAY_BUFFER), Calls::u(7)}));
    fx.run(fx.c.make("glBufferData",
                     {Calls::u(GL_ARRAY_BUFFER), Calls::i(24),
                      Calls::blob(std::vector<uint8_t>(24)), Calls::u(GL_STATIC_DRAW)}));
    fx.run(fx.c.make("glVertexAttribPointer", {Calls::u(0), Calls::i(2), Calls::u(GL_FLOAT),
                                               Calls::u(0), Calls::i(0), Calls::ptr(0)}));
    fx.run(fx.c.make("glEnableVertexAttribArray", {Calls::u(0)}));
    fx.run(fx.c.make("glDrawArrays", {Calls::u(kPatches), Calls::i(0), Calls::i(3)}));
    auto tex = fx.rec.all<gcs::TexturePkt>();
    ASSERT_EQ(tex.size(), 1u);
    EXPECT_EQ(tex[0]->desc.format, gcs::Format::RGBA32F);
    EXPECT_EQ(tex[0]->desc.levels, 3u)
        << "immutable storage: all three levels, so the mipmap filter is complete";
    EXPECT_TRUE(tex[0]->desc.complete);
    EXPECT_EQ(tex[0]->desc.min_filter, uint32_t(GL_NEAREST_MIPMAP_LINEAR));
    fx.run(fx.c.make("glBindSampler", {Calls::u(0), Calls::u(2)}));
    fx.run(fx.c.make("glDrawArrays", {Calls::u(kPatches), Calls::i(0), Calls::i(3)}));
    tex = fx.rec.all<gcs::TexturePkt>();
    ASSERT_EQ(tex.size(), 2u);
    EXPECT_EQ(tex[1]->desc.min_filter, uint32_t(GL_NEAREST)) << "the sampler object's filter";
    EXPECT_EQ(tex[1]->desc.wrap_s, uint32_t(GL_CLAMP_TO_EDGE));
    EXPECT_EQ(tex[1]->desc.address[0][0], tex[0]->desc.address[0][0])
        << "with the texture's images";
    fx.run(fx.c.make("glBindSampler", {Calls::u(0), Calls::u(0)}));
    fx.run(fx.c.make("glDrawArrays", {Calls::u(kPatches), Calls::i(0), Calls::i(3)}));
    tex = fx.rec.all<gcs::TexturePkt>();
    ASSERT_EQ(tex.size(), 3u);
    EXPECT_EQ(tex[2]->desc.min_filter, uint32_t(GL_NEAREST_MIPMAP_LINEAR))
        << "unbound: the texture's own state again";
}

// GL 4.6 §10.1.15 / §11.2: patches are drawn only with tessellation shaders,
// and a tessellating program draws only patches; GL ignores the draw with an
// INVALID_OPERATION, and so does the driver (counted, nothing drawn).
TEST(DriverGl4, PatchesAndTessellationShadersGoTogether) {
    Gl4 fx;
    fx.tess_program();
    fx.run(fx.c.make("glGenBuffers", {Calls::i(1), Calls::arr(Calls::u(7))}));
    fx.run(fx.c.make("glBindBuffer", {Calls::u(GL_ARRAY_BUFFER), Calls::u(7)}));
    fx.run(fx.c.make("glBufferData",
                     {Calls::u(GL_ARRAY_BUFFER), Calls::i(24),
                      Calls::blob(std::vector<uint8_t>(24)), Calls::u(GL_STATIC_DRAW)}));
    fx.run(fx.c.make("glVertexAttribPointer", {Calls::u(0), Calls::i(2), Calls::u(GL_FLOAT),
                                               Calls::u(0), Calls::i(0), Calls::ptr(0)}));
    fx.run(fx.c.make("glEnableVertexAttribArray", {Calls::u(0)}));
    fx.run(fx.c.make("glDrawArrays", {Calls::u(GL_TRIANGLES), Calls::i(0), Calls::i(3)}));
    EXPECT_TRUE(fx.rec.all<gcs::DrawPkt>().empty());
    size_t errors = 0;
    for (const auto& [what, n] : fx.drv->stats().gl_errors)
        errors += what.find("GL_PATCHES") != std::string::npos ? n : 0;
    EXPECT_EQ(errors, 1u);
    // A program with a control shader and no evaluation shader is not
    // modelled (one without a control shader is: see
    // DefaultPatchLevelsAreRegistersAndAProgramMayLackAControlShader); the
    // driver says so.
    Gl4 half;
    half.run(half.c.make("glCreateProgram", {}, Calls::u(3)));
    half.shader(1, GL_VERTEX_SHADER, "#version 450 core\nvoid main() {}\n");
    half.shader(2, kTessControl,
                "#version 450 core\nlayout(vertices = 3) out;\nvoid main() { "
                "gl_TessLevelOuter[0] = 1.0; }\n");
    half.shader(5, GL_FRAGMENT_SHADER,
                "#version 450 core\nout vec4 o;\nvoid main() { o = vec4(1.0); }\n");
    try {
        half.run(half.c.make("glLinkProgram", {Calls::u(3)}));
        FAIL() << "expected an error";
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("no tessellation evaluation shader"),
                  std::string::npos)
            << e.what();
    }
}

// Desktop GL captured with apitrace trace --api gl: GLX contexts and
// drawables instead of EGL's. A window's size comes from apitrace's fake
// glViewport after glXMakeCurrent, as after eglMakeCurrent.
TEST(DriverGl4, GlxContextsDrawablesAndSwaps) {
    Recorder rec;
    driver::GlDriver drv(rec, {});
    Calls c;
    drv.call(c.make("glXCreateContextAttribsARB",
                    {Calls::ptr(1), Calls::ptr(2), Calls::null(), Calls::u(1), Calls::arr()},
                    Calls::ptr(0x70)));
    drv.call(c.make("glXMakeCurrent", {Calls::ptr(1), Calls::u(2097154), Calls::ptr(0x70)},
                    Calls::u(1)));
    drv.call(c.make("glViewport", {Calls::i(0), Calls::i(0), Calls::i(40), Calls::i(30)},
                    std::nullopt, trace::Call::Fake));
    drv.call(c.make("glClearColor", {Calls::f(1), Calls::f(0), Calls::f(0), Calls::f(1)}));
    drv.call(c.make("glClear", {Calls::u(GL_COLOR_BUFFER_BIT)}));
    drv.call(c.make("glXSwapBuffers", {Calls::ptr(1), Calls::u(2097154)}));
    const auto present = rec.all<gcs::PresentPkt>();
    ASSERT_EQ(present.size(), 1u);
    EXPECT_EQ(present[0]->color.width, 40u);
    EXPECT_EQ(present[0]->color.height, 30u);
    ASSERT_EQ(rec.all<gcs::ClearPkt>().size(), 1u);
    EXPECT_TRUE(drv.stats().unsupported.empty());
    // A shader without #version in a GLX context is desktop GLSL 1.10: a
    // fragment shader needs no default precision (GLSL ES 1.00 §4.5.3 would
    // reject this one).
    drv.call(c.make("glCreateShader", {Calls::u(GL_FRAGMENT_SHADER)}, Calls::u(1)));
    drv.call(
        c.make("glShaderSource",
               {Calls::u(1), Calls::i(1),
                Calls::arr(Calls::s("void main() { float x = 0.5; gl_FragColor = vec4(x); }\n")),
                Calls::null()}));
    EXPECT_NO_THROW(drv.call(c.make("glCompileShader", {Calls::u(1)})));
}

// Multiple render targets: colour attachments 1-3 and glDrawBuffers are
// framebuffer state; MORE_COLOR_TARGETS carries targets 1-3, and only a
// framebuffer that uses them sends it.
TEST(DriverGl4, DrawBuffersSendTheExtraColourTargets) {
    Gl4 fx;
    fx.run(fx.c.make("glGenTextures",
                     {Calls::i(3), Calls::arr(Calls::u(1), Calls::u(2), Calls::u(3))}));
    for (uint32_t t = 1; t <= 3; ++t) {
        fx.run(fx.c.make("glBindTexture", {Calls::u(GL_TEXTURE_2D), Calls::u(t)}));
        fx.run(fx.c.make(
            "glTexImage2D",
            {Calls::u(GL_TEXTURE_2D), Calls::i(0), Calls::u(GL_RGBA16F), Calls::i(64), Calls::i(32),
             Calls::i(0), Calls::u(GL_RGBA), Calls::u(GL_HALF_FLOAT), Calls::null()}));
    }
    fx.run(fx.c.make("glGenFramebuffers", {Calls::i(1), Calls::arr(Calls::u(9))}));
    fx.run(fx.c.make("glBindFramebuffer", {Calls::u(GL_FRAMEBUFFER), Calls::u(9)}));
    for (uint32_t k = 0; k < 3; ++k)
        fx.run(fx.c.make("glFramebufferTexture2D",
                         {Calls::u(GL_FRAMEBUFFER), Calls::u(GL_COLOR_ATTACHMENT0 + k),
                          Calls::u(GL_TEXTURE_2D), Calls::u(k + 1), Calls::i(0)}));
    fx.run(fx.c.make("glClear", {Calls::u(GL_COLOR_BUFFER_BIT)}));
    EXPECT_TRUE(fx.rec.all<gcs::MoreColorTargetsPkt>().empty()) << "draw buffer 0 only, by default";
    fx.run(fx.c.make("glDrawBuffers", {Calls::i(3), Calls::arr(Calls::u(GL_COLOR_ATTACHMENT0),
                                                               Calls::u(GL_COLOR_ATTACHMENT1),
                                                               Calls::u(GL_COLOR_ATTACHMENT2))}));
    fx.run(fx.c.make("glClear", {Calls::u(GL_COLOR_BUFFER_BIT)}));
    auto more = fx.rec.all<gcs::MoreColorTargetsPkt>();
    ASSERT_EQ(more.size(), 1u);
    EXPECT_EQ(more[0]->color[0].format, gcs::Format::RGBA16F);
    EXPECT_EQ(more[0]->color[1].format, gcs::Format::RGBA16F);
    EXPECT_FALSE(more[0]->color[2].valid());
    EXPECT_NE(more[0]->color[0].address, more[0]->color[1].address);
    // Back to the window: the extra targets go.
    fx.run(fx.c.make("glBindFramebuffer", {Calls::u(GL_FRAMEBUFFER), Calls::u(0)}));
    fx.run(fx.c.make("glClear", {Calls::u(GL_COLOR_BUFFER_BIT)}));
    more = fx.rec.all<gcs::MoreColorTargetsPkt>();
    ASSERT_EQ(more.size(), 2u);
    EXPECT_FALSE(more[1]->color[0].valid());
    // Outputs that do not go one to one to attachments are a clear error.
    fx.run(fx.c.make("glBindFramebuffer", {Calls::u(GL_FRAMEBUFFER), Calls::u(9)}));
    try {
        fx.run(
            fx.c.make("glDrawBuffers", {Calls::i(2), Calls::arr(Calls::u(GL_COLOR_ATTACHMENT1),
                                                                Calls::u(GL_COLOR_ATTACHMENT0))}));
        fx.run(
            fx.c.make("glDrawBuffers", {Calls::i(2), Calls::arr(Calls::u(GL_COLOR_ATTACHMENT0),
                                                                Calls::u(GL_COLOR_ATTACHMENT2))}));
        FAIL() << "expected an error";
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("GL_COLOR_ATTACHMENT"), std::string::npos) << e.what();
    }
}

// GL 4.6 §7.6.2: a block declared with layout(binding = N) starts at binding
// point N; glUniformBlockBinding can still move it.
TEST(DriverGl4, UniformBlocksStartAtTheirLayoutBinding) {
    Gl4 fx;
    fx.run(fx.c.make("glCreateProgram", {}, Calls::u(3)));
    fx.shader(1, GL_VERTEX_SHADER,
              "#version 450 core\nlayout(std140, binding = 3) uniform Camera { mat4 mvp; };\n"
              "layout(location = 0) in vec4 p;\nvoid main() { gl_Position = mvp * p; }\n");
    fx.shader(2, GL_FRAGMENT_SHADER,
              "#version 450 core\nlayout(std140) uniform Tint { vec4 tint; };\nout vec4 o;\nvoid "
              "main() { o = tint; }\n");
    fx.run(fx.c.make("glLinkProgram", {Calls::u(3)}));
    fx.run(fx.c.make("glUseProgram", {Calls::u(3)}));
    const auto* iface = fx.drv->program_interface(3);
    ASSERT_NE(iface, nullptr);
    ASSERT_EQ(iface->blocks.size(), 2u);
    auto cam = iface->block_index("Camera"), tint = iface->block_index("Tint");
    ASSERT_TRUE(cam && tint);
    EXPECT_EQ(iface->blocks[*cam].initial_binding, 3u);
    EXPECT_EQ(iface->blocks[*tint].initial_binding, 0u);
    fx.run(fx.c.make("glGenBuffers",
                     {Calls::i(3), Calls::arr(Calls::u(7), Calls::u(8), Calls::u(9))}));
    fx.run(fx.c.make("glBindBuffer", {Calls::u(kUniformBuffer), Calls::u(8)}));
    fx.run(fx.c.make("glBufferData", {Calls::u(kUniformBuffer), Calls::i(64), Calls::null(),
                                      Calls::u(GL_STATIC_DRAW)}));
    fx.run(fx.c.make("glBindBufferBase", {Calls::u(kUniformBuffer), Calls::u(3), Calls::u(8)}));
    fx.run(fx.c.make("glBindBuffer", {Calls::u(kUniformBuffer), Calls::u(9)}));
    fx.run(fx.c.make("glBufferData", {Calls::u(kUniformBuffer), Calls::i(16), Calls::null(),
                                      Calls::u(GL_STATIC_DRAW)}));
    fx.run(fx.c.make("glBindBufferBase", {Calls::u(kUniformBuffer), Calls::u(0), Calls::u(9)}));
    fx.run(fx.c.make("glBindBuffer", {Calls::u(GL_ARRAY_BUFFER), Calls::u(7)}));
    fx.run(fx.c.make("glBufferData",
                     {Calls::u(GL_ARRAY_BUFFER), Calls::i(48),
                      Calls::blob(std::vector<uint8_t>(48)), Calls::u(GL_STATIC_DRAW)}));
    fx.run(fx.c.make("glVertexAttribPointer", {Calls::u(0), Calls::i(4), Calls::u(GL_FLOAT),
                                               Calls::u(0), Calls::i(0), Calls::ptr(0)}));
    fx.run(fx.c.make("glEnableVertexAttribArray", {Calls::u(0)}));
    fx.run(fx.c.make("glDrawArrays", {Calls::u(GL_TRIANGLES), Calls::i(0), Calls::i(3)}));
    const auto r = fx.rec.registers();
    using namespace gcs;
    EXPECT_EQ(r[ubo_reg(*cam, UBO_SIZE)], 64u) << "Camera reads binding point 3's buffer";
    EXPECT_EQ(r[ubo_reg(*tint, UBO_SIZE)], 16u) << "Tint reads binding point 0's";
    EXPECT_TRUE(fx.drv->stats().gl_errors.empty());
}

// A multisample GLX config (glXChooseFBConfig with GLX_SAMPLES 4): the
// context's window gets 4x colour and depth buffers, and each swap resolves
// them into the single-sample surface it presents. A multisample
// glXChooseVisual (the old path, whose visual we cannot follow to a
// context) stops the replay instead of drawing single-sampled.
TEST(DriverGl4, MultisampleGlxConfigsGiveMultisampleWindows) {
    Recorder rec;
    driver::GlDriver drv(rec, {});
    Calls c;
    drv.call(c.make(
        "glXChooseFBConfig",
        {Calls::ptr(1), Calls::i(0),
         Calls::arr(Calls::i(100000), Calls::i(1), Calls::i(100001), Calls::i(4), Calls::i(0)),
         Calls::arr(Calls::i(1))},
        Calls::arr(Calls::ptr(0x33))));
    drv.call(c.make("glXCreateContextAttribsARB",
                    {Calls::ptr(1), Calls::ptr(0x33), Calls::null(), Calls::u(1), Calls::arr()},
                    Calls::ptr(0x70)));
    drv.call(c.make("glXMakeCurrent", {Calls::ptr(1), Calls::u(2097154), Calls::ptr(0x70)},
                    Calls::u(1)));
    drv.call(c.make("glViewport", {Calls::i(0), Calls::i(0), Calls::i(40), Calls::i(30)},
                    std::nullopt, trace::Call::Fake));
    drv.call(c.make("glClear", {Calls::u(GL_COLOR_BUFFER_BIT)}));
    drv.call(c.make("glXSwapBuffers", {Calls::ptr(1), Calls::u(2097154)}));
    const auto targets = rec.all<gcs::RenderTargetsPkt>();
    ASSERT_FALSE(targets.empty());
    EXPECT_EQ(targets.back()->color.samples, 4u);
    EXPECT_EQ(targets.back()->depth.samples, 4u);
    const auto copies = rec.all<gcs::CopySurfacePkt>();
    const auto present = rec.all<gcs::PresentPkt>();
    ASSERT_EQ(copies.size(), 1u);
    ASSERT_EQ(present.size(), 1u);
    EXPECT_EQ(copies[0]->src, targets.back()->color);
    EXPECT_EQ(copies[0]->dst, present[0]->color);
    EXPECT_EQ(present[0]->color.samples, 1u);
    EXPECT_EQ(present[0]->color.width, 40u);
    try {
        drv.call(c.make("glXChooseVisual",
                        {Calls::ptr(1), Calls::i(0),
                         Calls::arr(Calls::i(4), Calls::i(100000), Calls::i(1), Calls::i(0))},
                        Calls::ptr(0x90)));
        ADD_FAILURE() << "a multisample visual was accepted";
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("multisample visuals"), std::string::npos) << e.what();
    }
}

// glXChooseVisual's list (GLX 1.4 §3.3.2): GLX_RGBA and GLX_DOUBLEBUFFER
// stand alone, every other name is followed by its value; a depth size of
// 16 is not GLX_ACCUM_BLUE_SIZE (16). An accumulation buffer asked there
// stops the replay by name, since the visual cannot be followed to the
// window (glXChooseFBConfig's can).
TEST(DriverGl4, GlxVisualListsAreReadNameByName) {
    Recorder rec;
    driver::GlDriver drv(rec, {});
    Calls c;
    EXPECT_NO_THROW(drv.call(
        c.make("glXChooseVisual",
               {Calls::ptr(1), Calls::i(0),
                Calls::arr(Calls::i(4), Calls::i(8), Calls::i(5), Calls::i(5), Calls::i(12),
                           Calls::i(16), Calls::i(13), Calls::i(1), Calls::i(0))},
               Calls::ptr(0x90))));
    try {
        drv.call(
            c.make("glXChooseVisual",
                   {Calls::ptr(1), Calls::i(0),
                    Calls::arr(Calls::i(4), Calls::i(5), Calls::i(14), Calls::i(16), Calls::i(0))},
                   Calls::ptr(0x91)));
        ADD_FAILURE() << "an accumulation buffer visual was accepted";
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("accumulation buffer visuals"), std::string::npos)
            << e.what();
    }
}

// glBindFragDataLocation (GL 4.6 §15.2.3): a binding that agrees with where
// the shader writes the output is followed; one that would move it stops the
// replay naming the call; one for a name the program does not output is
// ignored, as GL ignores it.
TEST(DriverGl4, FragDataLocationsThatAgreeAreFollowed) {
    for (const uint32_t color : {0u, 1u}) {
        Gl4 fx;
        fx.run(fx.c.make("glCreateProgram", {}, Calls::u(3)));
        fx.shader(
            1, GL_VERTEX_SHADER,
            "#version 330 core\nin vec2 p;\nvoid main() { gl_Position = vec4(p, 0.0, 1.0); }\n");
        fx.shader(5, GL_FRAGMENT_SHADER,
                  "#version 330 core\nout vec4 frag;\nvoid main() { frag = vec4(1.0); }\n");
        fx.run(fx.c.make("glBindFragDataLocation",
                         {Calls::u(3), Calls::u(0), Calls::s("nothing_by_this_name")}));
        fx.run(
            fx.c.make("glBindFragDataLocation", {Calls::u(3), Calls::u(color), Calls::s("frag")}));
        if (color == 0) {
            EXPECT_NO_THROW(fx.run(fx.c.make("glLinkProgram", {Calls::u(3)})));
            continue;
        }
        try {
            fx.run(fx.c.make("glLinkProgram", {Calls::u(3)}));
            ADD_FAILURE() << "an output moved to colour 1 linked";
        } catch (const Error& e) {
            EXPECT_NE(
                std::string(e.what()).find("glBindFragDataLocation of output frag to colour 1"),
                std::string::npos)
                << e.what();
        }
    }
}

// GL 4.6 §8.5: glTexImage3D's data is `depth` images of width x height, each
// a layer of an array texture (§8.4.4.1: image k follows k whole images);
// every layer is a 2D image of its own, here one after the other, which
// glTexSubImage3D, glGenerateMipmap (per layer) and glFramebufferTextureLayer
// (one layer as the colour buffer, §9.2.8) address.
TEST(Driver, ArrayTextureLayersAreImagesOfTheirOwn) {
    Fixture fx;
    fx.run(fx.c.make("glGenTextures", {Calls::i(1), Calls::arr(Calls::u(5))}));
    fx.run(fx.c.make("glBindTexture", {Calls::u(GL_TEXTURE_2D_ARRAY), Calls::u(5)}));
    std::vector<uint8_t> px(2 * 2 * 4 * 3);
    for (size_t i = 0; i < px.size(); ++i) px[i] = uint8_t(i / 16 + 1);  // layer k: bytes k + 1
    fx.run(fx.c.make("glTexImage3D",
                     {Calls::u(GL_TEXTURE_2D_ARRAY), Calls::i(0), Calls::u(GL_RGBA8), Calls::i(2),
                      Calls::i(2), Calls::i(3), Calls::i(0), Calls::u(GL_RGBA),
                      Calls::u(GL_UNSIGNED_BYTE), Calls::blob(px)}));
    auto ws = fx.rec.all<gcs::WriteSurfacePkt>();
    ASSERT_EQ(ws.size(), 3u);
    const uint64_t layer_bytes = ws[0]->dst.layout().size_bytes(), base = ws[0]->dst.address;
    for (uint32_t k = 0; k < 3; ++k) {
        EXPECT_EQ(ws[k]->dst.address, ws[0]->dst.address + k * layer_bytes);
        EXPECT_EQ(ws[k]->data, std::vector<uint8_t>(16, uint8_t(k + 1)));
    }
    // One texel of layer 2.
    fx.run(fx.c.make("glTexSubImage3D",
                     {Calls::u(GL_TEXTURE_2D_ARRAY), Calls::i(0), Calls::i(1), Calls::i(0),
                      Calls::i(2), Calls::i(1), Calls::i(1), Calls::i(1), Calls::u(GL_RGBA),
                      Calls::u(GL_UNSIGNED_BYTE), Calls::blob({9, 9, 9, 9})}));
    ws = fx.rec.all<gcs::WriteSurfacePkt>();
    ASSERT_EQ(ws.size(), 4u);
    EXPECT_EQ(ws[3]->dst.address, ws[0]->dst.address + 2 * layer_bytes);
    EXPECT_EQ(ws[3]->x, 1u);
    // A layer beyond the image is out of bounds: a GL error, nothing written.
    fx.run(fx.c.make("glTexSubImage3D",
                     {Calls::u(GL_TEXTURE_2D_ARRAY), Calls::i(0), Calls::i(0), Calls::i(0),
                      Calls::i(3), Calls::i(1), Calls::i(1), Calls::i(1), Calls::u(GL_RGBA),
                      Calls::u(GL_UNSIGNED_BYTE), Calls::blob({9, 9, 9, 9})}));
    EXPECT_EQ(fx.rec.all<gcs::WriteSurfacePkt>().size(), 4u);
    // Mipmaps of an array keep its layers.
    fx.run(fx.c.make("glGenerateMipmap", {Calls::u(GL_TEXTURE_2D_ARRAY)}));
    auto gm = fx.rec.all<gcs::GenerateMipmapPkt>();
    ASSERT_EQ(gm.size(), 1u);
    EXPECT_EQ(gm[0]->desc.type, gcs::TextureType::Tex2DArray);
    EXPECT_EQ(gm[0]->desc.levels, 2u);
    EXPECT_EQ(gm[0]->desc.level_images(1), 3u);
    // Layer 1 as the colour buffer of a framebuffer object.
    fx.run(fx.c.make("glGenFramebuffers", {Calls::i(1), Calls::arr(Calls::u(4))}));
    fx.run(fx.c.make("glBindFramebuffer", {Calls::u(GL_FRAMEBUFFER), Calls::u(4)}));
    fx.run(fx.c.make("glFramebufferTextureLayer",
                     {Calls::u(GL_FRAMEBUFFER), Calls::u(GL_COLOR_ATTACHMENT0), Calls::u(5),
                      Calls::i(0), Calls::i(1)}));
    fx.run(fx.c.make("glClear", {Calls::u(GL_COLOR_BUFFER_BIT)}));
    auto rt = fx.rec.all<gcs::RenderTargetsPkt>();
    ASSERT_FALSE(rt.empty());
    EXPECT_EQ(rt.back()->color.address, base + layer_bytes);
    EXPECT_EQ(rt.back()->color.width, 2u);
}

// A 3D texture's levels halve in depth too (GL 4.6 §8.14.3), and a 1D
// array's image rows are its layers (glTexImage2D of GL_TEXTURE_1D_ARRAY).
TEST(Driver, VolumeLevelsHalveTheirDepthAndOneDArrayRowsAreLayers) {
    Fixture fx(false, true);
    fx.run(fx.c.make("glGenTextures", {Calls::i(1), Calls::arr(Calls::u(5))}));
    fx.run(fx.c.make("glBindTexture", {Calls::u(GL_TEXTURE_3D), Calls::u(5)}));
    fx.run(fx.c.make("glTexStorage3D", {Calls::u(GL_TEXTURE_3D), Calls::i(3), Calls::u(GL_RGBA8),
                                        Calls::i(4), Calls::i(2), Calls::i(8)}));
    fx.run(fx.c.make("glGenerateMipmap", {Calls::u(GL_TEXTURE_3D)}));
    auto gm = fx.rec.all<gcs::GenerateMipmapPkt>();
    ASSERT_EQ(gm.size(), 1u);
    EXPECT_EQ(gm[0]->desc.type, gcs::TextureType::Tex3D);
    EXPECT_EQ(gm[0]->desc.depth, 8u);
    EXPECT_EQ(gm[0]->desc.level_images(2), 2u);
    fx.run(fx.c.make("glBindTexture", {Calls::u(0x8C18 /* GL_TEXTURE_1D_ARRAY */), Calls::u(6)}));
    std::vector<uint8_t> px = {1, 1, 1, 1, 1, 1, 1, 1, 2, 2, 2, 2, 2, 2, 2, 2};  // 2 x 2 layers
    fx.run(fx.c.make("glTexImage2D", {Calls::u(0x8C18), Calls::i(0), Calls::u(GL_RGBA), Calls::i(2),
                                      Calls::i(2), Calls::i(0), Calls::u(GL_RGBA),
                                      Calls::u(GL_UNSIGNED_BYTE), Calls::blob(px)}));
    auto ws = fx.rec.all<gcs::WriteSurfacePkt>();
    ASSERT_EQ(ws.size(), 2u);
    EXPECT_EQ(ws[0]->h, 1u);
    EXPECT_EQ(ws[1]->data, std::vector<uint8_t>(8, 2));
    EXPECT_EQ(ws[1]->dst.address, ws[0]->dst.address + ws[0]->dst.layout().size_bytes());
}

// GL 4.6 §10.4: glMultiDrawArrays "behaves identically to DrawArrays"
// called drawcount times with first[i] and count[i], and glMultiDrawElements
// to DrawElements with count[i] and indices[i].
TEST(Driver, MultiDrawsAreTheirSingleDrawsInOrder) {
    Fixture fx;  // EXT_multi_draw_arrays in OpenGL ES
    fx.program();
    fx.vertex_buffer();
    fx.run(fx.c.make("glMultiDrawArrays",
                     {Calls::u(GL_TRIANGLES), Calls::arr(Calls::i(0), Calls::i(1)),
                      Calls::arr(Calls::i(3), Calls::i(2)), Calls::i(2)}));
    auto draws = fx.rec.all<gcs::DrawPkt>();
    ASSERT_EQ(draws.size(), 2u);
    EXPECT_EQ(draws[0]->first, 0u);
    EXPECT_EQ(draws[0]->count, 3u);
    EXPECT_EQ(draws[1]->first, 1u);
    EXPECT_EQ(draws[1]->count, 2u);
    // Client-memory indices, one array a draw.
    fx.run(fx.c.make(
        "glMultiDrawElements",
        {Calls::u(GL_TRIANGLES), Calls::arr(Calls::i(3), Calls::i(3)), Calls::u(GL_UNSIGNED_BYTE),
         Calls::arr(Calls::blob({0, 1, 2}), Calls::blob({2, 1, 0})), Calls::i(2)}));
    draws = fx.rec.all<gcs::DrawPkt>();
    ASSERT_EQ(draws.size(), 4u);
    EXPECT_EQ(draws[2]->count, 3u);
    EXPECT_NE(draws[2]->index_size, 0u);
    EXPECT_NE(draws[3]->index_address, 0u);
    // IBM_multimode_draw_arrays: a mode per draw.
    fx.run(fx.c.make("glMultiModeDrawArraysIBM",
                     {Calls::arr(Calls::u(GL_TRIANGLES), Calls::u(GL_POINTS)),
                      Calls::arr(Calls::i(0), Calls::i(0)), Calls::arr(Calls::i(3), Calls::i(1)),
                      Calls::i(2), Calls::i(4)}));
    draws = fx.rec.all<gcs::DrawPkt>();
    ASSERT_EQ(draws.size(), 6u);
    EXPECT_EQ(draws[4]->mode, uint32_t(GL_TRIANGLES));
    EXPECT_EQ(draws[5]->mode, uint32_t(GL_POINTS));
    // A count array shorter than drawcount is bad input, named.
    EXPECT_THROW(
        fx.run(fx.c.make("glMultiDrawArrays", {Calls::u(GL_TRIANGLES), Calls::arr(Calls::i(0)),
                                               Calls::arr(Calls::i(3)), Calls::i(2)})),
        Error);
}
