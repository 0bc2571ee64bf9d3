#pragma once

// Writes small synthetic apitrace captures, each built to be bound by one
// block of the GPU: a full-window quad with a chosen fragment shader and
// texture, drawn for a number of frames. They go through the same reader,
// driver and GPU as captured traces.

#include <EGL/egl.h>
#include <GLES2/gl2.h>

#include <cstring>
#include <map>
#include <string>

#include "support/calls.hpp"
#include "trace/writer.hpp"

namespace gpusim::test {

class SyntheticTrace {
  public:
    // An OpenGL ES context, or with `desktop` an OpenGL 4.5 core one.
    SyntheticTrace(const std::string& path, uint32_t w, uint32_t h, bool desktop = false)
        : w_(w), h_(h), out_(path, {{"process.name", "synthetic"}}) {
        call("eglBindAPI", {Calls::u(desktop ? EGL_OPENGL_API : EGL_OPENGL_ES_API)}, Calls::u(1));
        call("eglCreateWindowSurface", {Calls::ptr(1), Calls::ptr(2), Calls::u(3), Calls::arr()},
             Calls::ptr(0x50));
        call("eglCreateContext", {Calls::ptr(1), Calls::ptr(2), Calls::null(), Calls::arr()},
             Calls::ptr(0x60));
        call("eglMakeCurrent",
             {Calls::ptr(1), Calls::ptr(0x50), Calls::ptr(0x50), Calls::ptr(0x60)}, Calls::u(1));
        // apitrace's fake glViewport after eglMakeCurrent gives the window's size.
        out_.write(c_.make("glViewport",
                           {Calls::i(0), Calls::i(0), Calls::i(int(w)), Calls::i(int(h))},
                           std::nullopt, trace::Call::Fake));
    }

    void call(const std::string& name, std::vector<trace::Value> args,
              std::optional<trace::Value> ret = std::nullopt) {
        out_.write(c_.make(name, std::move(args), std::move(ret)));
    }

    // Program 3 from shaders of the given GL types (GL_VERTEX_SHADER, ...).
    void program(const std::vector<std::pair<uint32_t, std::string>>& shaders) {
        call("glCreateProgram", {}, Calls::u(3));
        uint32_t n = 10;
        for (const auto& [type, src] : shaders) {
            call("glCreateShader", {Calls::u(type)}, Calls::u(n));
            call("glShaderSource",
                 {Calls::u(n), Calls::i(1), Calls::arr(Calls::s(src)), Calls::null()});
            call("glCompileShader", {Calls::u(n)});
            call("glAttachShader", {Calls::u(3), Calls::u(n)});
            ++n;
        }
        call("glLinkProgram", {Calls::u(3)});
        call("glUseProgram", {Calls::u(3)});
    }

    // Program `id` (default 3, with shaders 1 and 2; others use shaders
    // 10 id + 1 and 10 id + 2) from a fragment shader and a pass-through
    // vertex shader of attribute 0.
    void program(const std::string& fs, uint32_t id = 3) {
        const std::string vs =
            "attribute vec2 pos;\nvarying vec2 uv;\n"
            "void main() { uv = pos * 0.5 + 0.5; gl_Position = vec4(pos, 0.0, 1.0); }\n";
        const uint32_t v = id == 3 ? 1 : 10 * id + 1, f = v + 1;
        call("glCreateShader", {Calls::u(GL_VERTEX_SHADER)}, Calls::u(v));
        call("glShaderSource", {Calls::u(v), Calls::i(1), Calls::arr(Calls::s(vs)), Calls::null()});
        call("glCompileShader", {Calls::u(v)});
        call("glCreateShader", {Calls::u(GL_FRAGMENT_SHADER)}, Calls::u(f));
        call("glShaderSource", {Calls::u(f), Calls::i(1), Calls::arr(Calls::s(fs)), Calls::null()});
        call("glCompileShader", {Calls::u(f)});
        call("glCreateProgram", {}, Calls::u(id));
        call("glAttachShader", {Calls::u(id), Calls::u(v)});
        call("glAttachShader", {Calls::u(id), Calls::u(f)});
        call("glBindAttribLocation", {Calls::u(id), Calls::u(0), Calls::s("pos")});
        call("glLinkProgram", {Calls::u(id)});
        call("glUseProgram", {Calls::u(id)});
    }

    // An RGBA8 texture of pseudo-random texels (so nothing compresses or repeats).
    void texture(uint32_t size, uint32_t min_filter, uint32_t mag_filter, bool mipmaps) {
        std::vector<uint8_t> texels(size_t(size) * size * 4);
        uint32_t s = 12345;
        for (auto& b : texels) {
            s = s * 1664525u + 1013904223u;
            b = uint8_t(s >> 24);
        }
        call("glGenTextures", {Calls::i(1), Calls::arr(Calls::u(7))});
        call("glBindTexture", {Calls::u(GL_TEXTURE_2D), Calls::u(7)});
        call("glTexImage2D", {Calls::u(GL_TEXTURE_2D), Calls::i(0), Calls::u(GL_RGBA),
                              Calls::i(size), Calls::i(size), Calls::i(0), Calls::u(GL_RGBA),
                              Calls::u(GL_UNSIGNED_BYTE), Calls::blob(texels)});
        if (mipmaps) call("glGenerateMipmap", {Calls::u(GL_TEXTURE_2D)});
        call("glTexParameteri",
             {Calls::u(GL_TEXTURE_2D), Calls::u(GL_TEXTURE_MIN_FILTER), Calls::i(min_filter)});
        call("glTexParameteri",
             {Calls::u(GL_TEXTURE_2D), Calls::u(GL_TEXTURE_MAG_FILTER), Calls::i(mag_filter)});
    }

    // A size x size texture of pseudo-random blocks of a compressed format
    // (`block_bytes` a 4x4 block), one level, GL_NEAREST.
    void compressed_texture(uint32_t size, uint32_t internal, uint32_t block_bytes) {
        const uint32_t blocks = (size + 3) / 4;
        std::vector<uint8_t> data(size_t(blocks) * blocks * block_bytes);
        uint32_t s = 777;
        for (auto& b : data) {
            s = s * 1664525u + 1013904223u;
            b = uint8_t(s >> 24);
        }
        call("glGenTextures", {Calls::i(1), Calls::arr(Calls::u(7))});
        call("glBindTexture", {Calls::u(GL_TEXTURE_2D), Calls::u(7)});
        call("glCompressedTexImage2D",
             {Calls::u(GL_TEXTURE_2D), Calls::i(0), Calls::u(internal), Calls::i(size),
              Calls::i(size), Calls::i(0), Calls::i(int64_t(data.size())), Calls::blob(data)});
        for (uint32_t pname : {uint32_t(GL_TEXTURE_MIN_FILTER), uint32_t(GL_TEXTURE_MAG_FILTER)})
            call("glTexParameteri",
                 {Calls::u(GL_TEXTURE_2D), Calls::u(pname), Calls::i(GL_NEAREST)});
    }

    // Two triangles covering the window, in a vertex buffer at attribute 0.
    void quad() {
        const float v[] = {-1, -1, 1, -1, 1, 1, -1, -1, 1, 1, -1, 1};
        std::vector<uint8_t> bytes(sizeof v);
        std::memcpy(bytes.data(), v, sizeof v);
        call("glGenBuffers", {Calls::i(1), Calls::arr(Calls::u(5))});
        call("glBindBuffer", {Calls::u(GL_ARRAY_BUFFER), Calls::u(5)});
        call("glBufferData", {Calls::u(GL_ARRAY_BUFFER), Calls::i(int64_t(bytes.size())),
                              Calls::blob(bytes), Calls::u(GL_STATIC_DRAW)});
        call("glEnableVertexAttribArray", {Calls::u(0)});
        call("glVertexAttribPointer", {Calls::u(0), Calls::i(2), Calls::u(GL_FLOAT), Calls::u(0),
                                       Calls::i(0), Calls::ptr(0)});
    }

    // A float uniform of the current program (program() makes program 3).
    void uniform(const std::string& name, float v) {
        auto it = locations_.find(name);
        if (it == locations_.end()) {
            it = locations_.emplace(name, int64_t(locations_.size())).first;
            call("glGetUniformLocation", {Calls::u(3), Calls::s(name)}, Calls::i(it->second));
        }
        call("glUniform1f", {Calls::i(it->second), Calls::f(v)});
    }

    void draw() { call("glDrawArrays", {Calls::u(GL_TRIANGLES), Calls::i(0), Calls::i(6)}); }
    void clear() {
        call("glClearColor", {Calls::f(0), Calls::f(0), Calls::f(0), Calls::f(1)});
        call("glClear", {Calls::u(GL_COLOR_BUFFER_BIT)});
    }
    void swap() { call("eglSwapBuffers", {Calls::ptr(1), Calls::ptr(0x50)}, Calls::u(1)); }

    void frame() {
        call("glClearColor", {Calls::f(0), Calls::f(0), Calls::f(0), Calls::f(1)});
        call("glClear", {Calls::u(GL_COLOR_BUFFER_BIT)});
        call("glDrawArrays", {Calls::u(GL_TRIANGLES), Calls::i(0), Calls::i(6)});
        call("eglSwapBuffers", {Calls::ptr(1), Calls::ptr(0x50)}, Calls::u(1));
    }

    void close() { out_.close(); }

  private:
    uint32_t w_, h_;
    Calls c_;
    trace::Writer out_;
    std::map<std::string, int64_t> locations_;
};

// Scenes for the sensitivity tests.
// Texture-bandwidth bound: every pixel samples a texel on a new cache line
// of a texture four times the window's size (nearest, no mipmaps).
inline void write_bandwidth_scene(const std::string& path, uint32_t frames = 2) {
    SyntheticTrace t(path, 256, 256);
    t.program(
        "precision mediump float;\nvarying vec2 uv;\nuniform sampler2D tex;\n"
        "void main() { gl_FragColor = texture2D(tex, uv); }\n");
    t.texture(1024, GL_NEAREST, GL_NEAREST, false);
    t.quad();
    for (uint32_t f = 0; f < frames; ++f) t.frame();
    t.close();
}

// Shader bound: a long arithmetic loop per pixel, no memory to speak of.
inline void write_shader_scene(const std::string& path, uint32_t frames = 2) {
    SyntheticTrace t(path, 128, 128);
    t.program(
        "precision highp float;\nvarying vec2 uv;\n"
        "void main() {\n  vec4 c = vec4(uv, 0.5, 1.0);\n"
        "  for (int i = 0; i < 48; i++) { c = fract(c * 1.37 + c.yzwx * 0.21 + 0.13); }\n"
        "  gl_FragColor = c;\n}\n");
    t.quad();
    for (uint32_t f = 0; f < frames; ++f) t.frame();
    t.close();
}

// A minified texture (512 texels onto 128 pixels) with mipmaps, filtered
// with `min_filter`.
inline void write_minified_scene(const std::string& path, uint32_t min_filter) {
    SyntheticTrace t(path, 128, 128);
    t.program(
        "precision mediump float;\nvarying vec2 uv;\nuniform sampler2D tex;\n"
        "void main() { gl_FragColor = texture2D(tex, uv * 0.9 + 0.03); }\n");
    t.texture(512, min_filter, GL_LINEAR, true);
    t.quad();
    t.frame();
    t.frame();
    t.close();
}

// A full-window quad sampling a 64x64 texture texel for pixel (GL_NEAREST)
// on a 64x64 window: every texel is read once a frame. `internal` is a
// compressed format (with its block bytes), or 0 for RGBA8.
inline void write_texel_per_pixel_scene(const std::string& path, uint32_t internal,
                                        uint32_t block_bytes) {
    SyntheticTrace t(path, 64, 64);
    t.program(
        "precision mediump float;\nvarying vec2 uv;\nuniform sampler2D tex;\n"
        "void main() { gl_FragColor = texture2D(tex, uv); }\n");
    if (internal)
        t.compressed_texture(64, internal, block_bytes);
    else
        t.texture(64, GL_NEAREST, GL_NEAREST, false);
    t.quad();
    t.frame();
    t.close();
}

// Tessellation bound: a full-window quad as two triangle patches, every
// level `level` (equal spacing), OpenGL 4.5 core. The evaluation shader
// interpolates the corners; the fragment shader writes the barycentrics.
// Without a control shader (desktop GL, GL 4.6 §11.2.2) the evaluation
// shader reads the vertex shader's patch, and `level` is every default level
// (glPatchParameterfv): the same tessellation and the same pixels.
inline void write_tessellation_scene(const std::string& path, float level, uint32_t frames = 2,
                                     bool control_shader = true) {
    SyntheticTrace t(path, 64, 64, true);
    std::vector<std::pair<uint32_t, std::string>> shaders = {
        {0x8B31 /* GL_VERTEX_SHADER */,
         "#version 450 core\nlayout(location = 0) in vec2 pos;\nout vec2 vpos;\n"
         "void main() { vpos = pos; }\n"}};
    if (control_shader)
        shaders.push_back(
            {0x8E88 /* GL_TESS_CONTROL_SHADER */,
             "#version 450 core\nlayout(vertices = 3) out;\nin vec2 vpos[];\nout vec2 "
             "tpos[];\nuniform float level;\n"
             "void main() {\n  tpos[gl_InvocationID] = vpos[gl_InvocationID];\n"
             "  gl_TessLevelOuter[0] = level; gl_TessLevelOuter[1] = level; "
             "gl_TessLevelOuter[2] = level;\n"
             "  gl_TessLevelInner[0] = level;\n}\n"});
    const std::string in = control_shader ? "tpos" : "vpos";
    shaders.push_back({0x8E87 /* GL_TESS_EVALUATION_SHADER */,
                       "#version 450 core\nlayout(triangles, equal_spacing, ccw) in;\nin vec2 " +
                           in +
                           "[];\nout vec3 bary;\nvoid main() {\n  bary = gl_TessCoord;\n"
                           "  vec2 p = " +
                           in + "[0] * gl_TessCoord.x + " + in + "[1] * gl_TessCoord.y + " + in +
                           "[2] * gl_TessCoord.z;\n  gl_Position = vec4(p, 0.0, 1.0);\n}\n"});
    shaders.push_back({0x8B30 /* GL_FRAGMENT_SHADER */,
                       "#version 450 core\nin vec3 bary;\nout vec4 color;\nvoid main() { color = "
                       "vec4(bary, 1.0); }\n"});
    t.program(shaders);
    t.call("glGenVertexArrays", {Calls::i(1), Calls::arr(Calls::u(4))});
    t.call("glBindVertexArray", {Calls::u(4)});
    t.quad();
    t.call("glPatchParameteri", {Calls::u(0x8E72 /* GL_PATCH_VERTICES */), Calls::i(3)});
    if (!control_shader) {
        t.call("glPatchParameterfv",
               {Calls::u(0x8E74 /* GL_PATCH_DEFAULT_OUTER_LEVEL */),
                Calls::arr(Calls::f(level), Calls::f(level), Calls::f(level), Calls::f(level))});
        t.call("glPatchParameterfv", {Calls::u(0x8E73 /* GL_PATCH_DEFAULT_INNER_LEVEL */),
                                      Calls::arr(Calls::f(level), Calls::f(level))});
    }
    for (uint32_t f = 0; f < frames; ++f) {
        t.clear();
        if (control_shader) t.uniform("level", level);
        t.call("glDrawArrays", {Calls::u(0x000E /* GL_PATCHES */), Calls::i(0), Calls::i(6)});
        t.swap();
    }
    t.close();
}

// Geometry shading: the six corners of the full-window quad drawn as
// points; a geometry shader of two invocations makes a small square (a
// four-vertex triangle strip) of each, coloured by its invocation and input
// primitive, OpenGL 4.5 core.
inline void write_geometry_scene(const std::string& path, uint32_t frames = 2) {
    SyntheticTrace t(path, 64, 64, true);
    t.program({{0x8B31 /* GL_VERTEX_SHADER */,
                "#version 450 core\nlayout(location = 0) in vec2 pos;\nout vec2 vpos;\n"
                "void main() { vpos = pos * 0.5; gl_Position = vec4(vpos, 0.0, 1.0); }\n"},
               {0x8DD9 /* GL_GEOMETRY_SHADER */,
                "#version 450 core\nlayout(points, invocations = 2) in;\n"
                "layout(triangle_strip, max_vertices = 4) out;\nin vec2 vpos[];\nout vec4 "
                "color;\nvoid main() {\n"
                "  vec2 c = vpos[0] + vec2(0.1 * float(gl_InvocationID));\n"
                "  for (int i = 0; i < 4; ++i) {\n"
                "    color = vec4(float(gl_InvocationID), float(gl_PrimitiveIDIn) / 8.0, 1.0, "
                "1.0);\n"
                "    gl_Position = vec4(c + 0.1 * vec2(float(i & 1), float(i >> 1)), 0.0, 1.0);\n"
                "    EmitVertex();\n  }\n  EndPrimitive();\n}\n"},
               {0x8B30 /* GL_FRAGMENT_SHADER */,
                "#version 450 core\nin vec4 color;\nout vec4 o;\nvoid main() { o = color; }\n"}});
    t.call("glGenVertexArrays", {Calls::i(1), Calls::arr(Calls::u(4))});
    t.call("glBindVertexArray", {Calls::u(4)});
    t.quad();
    for (uint32_t f = 0; f < frames; ++f) {
        t.clear();
        t.call("glDrawArrays", {Calls::u(GL_POINTS), Calls::i(0), Calls::i(6)});
        t.swap();
    }
    t.close();
}

// --- Adversarial scenes: each built to break one fast method -----------------

// A fragment shader sampling `tex` at uv * scale + hash noise * jitter:
// jitter 0 walks the texture in order, jitter 1 jumps to a random texel per
// pixel (every access a new DRAM row).
inline const char* kScatterShader =
    "precision highp float;\nvarying vec2 uv;\nuniform sampler2D tex;\nuniform float "
    "scale;\nuniform float jitter;\n"
    "void main() {\n  vec2 n = fract(sin(vec2(dot(uv, vec2(12.9898, 78.233)), dot(uv, vec2(39.346, "
    "11.135)))) * 43758.5453);\n"
    "  gl_FragColor = texture2D(tex, fract(uv * scale + n * jitter));\n}\n";

// DRAM contention and bank conflicts: random texels of a large texture from
// every pixel, several frames.
inline void write_contention_scene(const std::string& path, uint32_t frames = 3) {
    SyntheticTrace t(path, 128, 128);
    t.program(kScatterShader);
    t.texture(1024, GL_NEAREST, GL_NEAREST, false);
    t.quad();
    for (uint32_t f = 0; f < frames; ++f) {
        t.clear();
        t.uniform("scale", 1.0f);
        t.uniform("jitter", 1.0f);
        t.draw();
        t.swap();
    }
    t.close();
}

// A capture that changes phase: the same draw every frame (so the driver's
// measures of every frame after the first are the same), but in the second
// half its texture accesses scatter.
inline void write_phase_scene(const std::string& path, uint32_t frames = 100) {
    SyntheticTrace t(path, 64, 64);
    t.program(kScatterShader);
    t.texture(512, GL_NEAREST, GL_NEAREST, false);
    t.quad();
    for (uint32_t f = 0; f < frames; ++f) {
        t.clear();
        t.uniform("scale", 1.0f);
        t.uniform("jitter", f < frames / 2 ? 0.0f : 1.0f);
        t.draw();
        t.swap();
    }
    t.close();
}

// Draws that share a program and a vertex count but not their cache
// behaviour: per frame, one draw reads the texture in order, the next
// scatters over it.
inline void write_overdraw_scene(const std::string& path, uint32_t frames = 3) {
    SyntheticTrace t(path, 128, 128);
    t.program(kScatterShader);
    t.texture(1024, GL_NEAREST, GL_NEAREST, false);
    t.quad();
    for (uint32_t f = 0; f < frames; ++f) {
        t.clear();
        t.uniform("scale", 1.0f);
        t.uniform("jitter", 0.0f);
        t.draw();
        t.uniform("jitter", 1.0f);
        t.draw();
        t.swap();
    }
    t.close();
}

// Latency-bound work with few warps: an 8x8 window, each pixel a chain of
// dependent texture reads.
inline void write_latency_scene(const std::string& path, uint32_t frames = 3) {
    SyntheticTrace t(path, 8, 8);
    t.program(
        "precision highp float;\nvarying vec2 uv;\nuniform sampler2D tex;\n"
        "void main() {\n  vec2 p = uv;\n"
        "  for (int i = 0; i < 16; i++) { p = texture2D(tex, p).xy; }\n"
        "  gl_FragColor = vec4(p, 0.0, 1.0);\n}\n");
    t.texture(1024, GL_NEAREST, GL_NEAREST, false);
    t.quad();
    for (uint32_t f = 0; f < frames; ++f) t.frame();
    t.close();
}

// A texture drawn in one frame and sampled by every later one. Each frame
// draws a pattern into a 64x64 texture through a framebuffer object, then
// the window's quad sampling texture A; only frame 1 draws into A, the others
// into B, which nothing reads. Every frame after the first thus issues the
// same work (the driver's frame measures match), and what frames 2 on show
// is what frame 1 drew: a frame sampling run that leaves frame 1 unrendered
// shows black there.
inline void write_render_to_texture_scene(const std::string& path, uint32_t frames = 12) {
    SyntheticTrace t(path, 64, 64);
    t.program(
        "precision mediump float;\nvarying vec2 uv;\n"
        "void main() { gl_FragColor = vec4(uv, 0.5, 1.0); }\n",
        4);
    t.program(
        "precision mediump float;\nvarying vec2 uv;\nuniform sampler2D tex;\n"
        "void main() { gl_FragColor = texture2D(tex, uv.yx); }\n",
        5);
    t.quad();
    // Textures 8 (A) and 9 (B), and framebuffers 1 and 2 drawing into them.
    for (uint32_t i = 0; i < 2; ++i) {
        const uint32_t tex = 8 + i, fbo = 1 + i;
        t.call("glGenTextures", {Calls::i(1), Calls::arr(Calls::u(tex))});
        t.call("glBindTexture", {Calls::u(GL_TEXTURE_2D), Calls::u(tex)});
        t.call("glTexImage2D",
               {Calls::u(GL_TEXTURE_2D), Calls::i(0), Calls::u(GL_RGBA), Calls::i(64), Calls::i(64),
                Calls::i(0), Calls::u(GL_RGBA), Calls::u(GL_UNSIGNED_BYTE), Calls::null()});
        for (uint32_t pname : {uint32_t(GL_TEXTURE_MIN_FILTER), uint32_t(GL_TEXTURE_MAG_FILTER)})
            t.call("glTexParameteri",
                   {Calls::u(GL_TEXTURE_2D), Calls::u(pname), Calls::i(GL_NEAREST)});
        t.call("glGenFramebuffers", {Calls::i(1), Calls::arr(Calls::u(fbo))});
        t.call("glBindFramebuffer", {Calls::u(GL_FRAMEBUFFER), Calls::u(fbo)});
        t.call("glFramebufferTexture2D", {Calls::u(GL_FRAMEBUFFER), Calls::u(GL_COLOR_ATTACHMENT0),
                                          Calls::u(GL_TEXTURE_2D), Calls::u(tex), Calls::i(0)});
    }
    for (uint32_t f = 0; f < frames; ++f) {
        t.call("glBindFramebuffer", {Calls::u(GL_FRAMEBUFFER), Calls::u(f == 1 ? 1 : 2)});
        t.call("glUseProgram", {Calls::u(4)});
        t.clear();
        t.draw();
        t.call("glBindFramebuffer", {Calls::u(GL_FRAMEBUFFER), Calls::u(0)});
        t.call("glUseProgram", {Calls::u(5)});
        t.call("glBindTexture", {Calls::u(GL_TEXTURE_2D), Calls::u(8)});
        t.clear();
        t.draw();
        t.swap();
    }
    t.close();
}

// Two draws whose order only the depth buffer keeps: both cover the window
// at depth 0.5 with GL_LESS. The first (red) discards every even column, so
// its depth tests and writes run late, in the ROP; the second (green) tests
// early. In order, green fails where red wrote (0.5 is not less than 0.5):
// red odd columns, green even ones. Had green's early tests run before
// red's late writes, green would pass everywhere and cover the red. Then
// many small independent draws: 32 blue tiles of 16x16 pixels over the top
// half, in front (depth 0.25).
inline void write_interlock_scene(const std::string& path, uint32_t frames = 2) {
    SyntheticTrace t(path, 128, 128);
    t.program(
        "precision mediump float;\n"
        "void main() {\n  if (mod(floor(gl_FragCoord.x), 2.0) == 0.0) discard;\n"
        "  gl_FragColor = vec4(1.0, 0.0, 0.0, 1.0);\n}\n",
        4);
    t.program(
        "precision mediump float;\nvoid main() { gl_FragColor = vec4(0.0, 1.0, 0.0, 1.0); }\n", 5);
    t.program({{GL_VERTEX_SHADER,
                "attribute vec2 pos;\nuniform vec2 at;\n"
                "void main() { gl_Position = vec4(at + (pos * 0.5 + 0.5) * 0.25, -0.5, 1.0); }\n"},
               {GL_FRAGMENT_SHADER,
                "precision mediump float;\n"
                "void main() { gl_FragColor = vec4(0.0, 0.0, 1.0, 1.0); }\n"}});
    t.call("glGetUniformLocation", {Calls::u(3), Calls::s("at")}, Calls::i(0));
    t.quad();
    t.call("glEnable", {Calls::u(GL_DEPTH_TEST)});
    t.call("glDepthFunc", {Calls::u(GL_LESS)});
    for (uint32_t f = 0; f < frames; ++f) {
        t.call("glClearColor", {Calls::f(0), Calls::f(0), Calls::f(0), Calls::f(1)});
        t.call("glClear", {Calls::u(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT)});
        t.call("glUseProgram", {Calls::u(4)});
        t.draw();
        t.call("glUseProgram", {Calls::u(5)});
        t.draw();
        t.call("glUseProgram", {Calls::u(3)});
        for (int y = 0; y < 4; ++y)
            for (int x = 0; x < 8; ++x) {
                t.call("glUniform2f", {Calls::i(0), Calls::f(-1.0f + 0.25f * float(x)),
                                       Calls::f(0.25f * float(y))});
                t.draw();
            }
        t.swap();
    }
    t.close();
}

}  // namespace gpusim::test
