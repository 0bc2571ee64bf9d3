/* Microbenchmarks for the measured datasheet (analysis/datasheet.py): each
 * mode is built so that one block of the GPU is the limit, the way GPU
 * microbenchmarking papers dissect real chips. OpenGL 3.3 core on an X11
 * window through EGL (captured by traces/capture.sh under Xvfb).
 *
 *   microbench MODE [FRAMES] [WIDTH HEIGHT]
 *
 * Frame 0 is a plain grey clear (the first frame shown in a new X11 EGL
 * window replays blank; see traces/reference-notes.tsv); every later frame
 * is the same work. Modes (the limit each is built for in brackets):
 *
 *   fill       16 window-sized quads of one constant colour       [ROP pixels]
 *   blend      the same, alpha-blended                            [ROP blend]
 *   depth      16 quads, colour writes off, each nearer than the last: every
 *              fragment passes the early depth test and writes    [early Z]
 *   reject     a near quad, then 16 behind it: hierarchical Z rejects them
 *                                                                 [traversal, Hi-Z]
 *   tex-nearest, tex-bilinear, tex-trilinear, tex-aniso
 *              8 lookups a pixel (constant texel offsets) of a 16x16 RGBA8
 *              texture (1 KiB with its mipmaps: resident in any texture L1),
 *              filtered that way                                  [texels]
 *   triangles  16 draws of 1024 triangles, one a pixel, a third of a pixel
 *              across and clear of its centre: set up, covering nothing
 *                                                                 [setup]
 *   vertices   32 draws of 384 vertices (12 KiB) with two vec4 attributes,
 *              in triangles outside the view (clipping rejects them)
 *                                                                 [vertex fetch]
 *   alu        1024 independent multiply-adds a pixel (8 vec4 accumulators)
 *                                                                 [ALU lanes]
 *   sfu        128 inverse square roots a pixel (8 independent chains)
 *                                                                 [SFU lanes]
 *   l1         8 texelFetch a pixel of a 1 KiB texture (16 lines): each
 *              texture instruction of a warp looks up all 16 lines
 *   l2, l2-large, dram
 *              8 texelFetch a pixel, each on a cache line of its own, the
 *              lines in order, over a texture of 24 KiB, 256 KiB or 8 MiB:
 *              the working set lives in the L2 (24 KiB for the small
 *              configs, 256 KiB, past every texture L1, for the large ones)
 *              or DRAM
 *                                                                 [bandwidth]
 *   latency    a chain of dependent texelFetch a pixel, 16 long in one draw
 *              and 48 in a second (run it in a window of one warp): the
 *              difference is 32 reads' latency                    [latency]
 *
 * Captured at 64x64 (the latency mode at 8x4, one warp; l2-large and dram
 * at 128x128, to read their whole texture each frame and more), so that targets (16 KiB) and
 * vertex data (24 and 12 KiB) fit the smallest config's L2; only the depth and
 * reject modes have a depth buffer.
 *
 * Nothing depends on the clock. */
#define GL_GLEXT_PROTOTYPES 1
#include <EGL/egl.h>
#include <GL/glcorearb.h>
#include <X11/Xlib.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <string>
#include <vector>

#include "scene_common.hpp"

#ifndef GL_TEXTURE_MAX_ANISOTROPY
#define GL_TEXTURE_MAX_ANISOTROPY 0x84FE
#endif

using scene::die;

namespace {

const char* kQuadVs =
    "#version 330 core\n"
    "layout(location = 0) in vec2 pos;\n"
    "uniform float depth;\n"
    "uniform vec2 scale;\n"
    "out vec2 uv;\n"
    "void main() {\n"
    "    uv = (pos * 0.5 + 0.5) * scale;\n"
    "    gl_Position = vec4(pos, depth, 1.0);\n"
    "}\n";

// A constant colour (no uniform loads: the fewest instructions a warp).
const char* kColourFs =
    "#version 330 core\n"
    "out vec4 c;\n"
    "void main() { c = vec4(0.9, 0.5, 0.2, 0.5); }\n";

// Eight lookups around uv at constant texel offsets (the offset rides in
// the texture instruction: no address arithmetic), one channel of each
// summed: a texture instruction and an add a lookup.
const char* kLookupFs =
    "#version 330 core\n"
    "uniform sampler2D t;\n"
    "in vec2 uv;\n"
    "out vec4 c;\n"
    "void main() {\n"
    "    float s = texture(t, uv).x + textureOffset(t, uv, ivec2(1, 0)).x;\n"
    "    s += textureOffset(t, uv, ivec2(2, 1)).x + textureOffset(t, uv, ivec2(3, 2)).x;\n"
    "    s += textureOffset(t, uv, ivec2(-1, 3)).x + textureOffset(t, uv, ivec2(-2, -1)).x;\n"
    "    s += textureOffset(t, uv, ivec2(-3, -2)).x + textureOffset(t, uv, ivec2(0, -3)).x;\n"
    "    c = vec4(s * 0.125);\n"
    "}\n";

// Eight texelFetch a pixel, each on a cache line of its own: read k of
// pixel p is line 8 p + k (mod lines, a multiple of 8) of a texture tiled
// in 8x8 tiles of four 64-byte lines (two rows each), so the pixel's lines
// are the four of tile 2 p and the four of the tile after it.
const char* kLinesFs =
    "#version 330 core\n"
    "uniform sampler2D t;\n"
    "uniform int tiles;\n"
    "uniform int tiles_x;\n"
    "uniform int width;\n"
    "out vec4 c;\n"
    "void main() {\n"
    "    int tile = ((int(gl_FragCoord.y) * width + int(gl_FragCoord.x)) * 2) % tiles;\n"
    "    ivec2 a = ivec2(tile % tiles_x, tile / tiles_x) * 8;\n"
    "    ivec2 b = ivec2((tile + 1) % tiles_x, (tile + 1) / tiles_x) * 8;\n"
    "    float s = texelFetch(t, a, 0).x + texelFetchOffset(t, a, 0, ivec2(0, 2)).x;\n"
    "    s += texelFetchOffset(t, a, 0, ivec2(0, 4)).x + texelFetchOffset(t, a, 0, ivec2(0, "
    "6)).x;\n"
    "    s += texelFetch(t, b, 0).x + texelFetchOffset(t, b, 0, ivec2(0, 2)).x;\n"
    "    s += texelFetchOffset(t, b, 0, ivec2(0, 4)).x + texelFetchOffset(t, b, 0, ivec2(0, "
    "6)).x;\n"
    "    c = vec4(s);\n"
    "}\n";

// The L1's: its 1 KiB (16x16, four tiles of four lines) holds 16 lines, and
// pixel (x, y) reads line (x + 8 y) mod 16 eight times (texels 0 to 7 of
// its row): each texelFetch of a warp looks up 16 lines, whatever the
// warp's shape (8x4 or 16x2 pixels).
const char* kL1Fs =
    "#version 330 core\n"
    "uniform sampler2D t;\n"
    "out vec4 c;\n"
    "void main() {\n"
    "    int l = (int(gl_FragCoord.x) + 8 * int(gl_FragCoord.y)) % 16;\n"
    "    ivec2 a = ivec2((l / 4) % 2, l / 8) * 8 + ivec2(0, (l % 4) * 2);\n"
    "    float s = texelFetch(t, a, 0).x + texelFetchOffset(t, a, 0, ivec2(1, 0)).x;\n"
    "    s += texelFetchOffset(t, a, 0, ivec2(2, 0)).x + texelFetchOffset(t, a, 0, ivec2(3, "
    "0)).x;\n"
    "    s += texelFetchOffset(t, a, 0, ivec2(4, 0)).x + texelFetchOffset(t, a, 0, ivec2(5, "
    "0)).x;\n"
    "    s += texelFetchOffset(t, a, 0, ivec2(6, 0)).x + texelFetchOffset(t, a, 0, ivec2(7, "
    "0)).x;\n"
    "    c = vec4(s);\n"
    "}\n";

const char* kMeshVs =
    "#version 330 core\n"
    "layout(location = 0) in vec4 pos;\n"
    "layout(location = 1) in vec4 col;\n"
    "out vec4 v;\n"
    "void main() { v = col; gl_Position = pos; }\n";

// The setup benchmark's: a position and nothing else.
const char* kSetupVs =
    "#version 330 core\n"
    "layout(location = 0) in vec2 pos;\n"
    "void main() { gl_Position = vec4(pos, 0.0, 1.0); }\n";

const char* kSetupFs =
    "#version 330 core\n"
    "out vec4 c;\n"
    "void main() { c = vec4(1.0); }\n";

const char* kMeshFs =
    "#version 330 core\n"
    "in vec4 v;\n"
    "out vec4 c;\n"
    "void main() { c = v; }\n";

std::string alu_fs() {
    std::string s =
        "#version 330 core\n"
        "in vec2 uv;\n"
        "uniform vec4 m;\n"
        "uniform vec4 n;\n"
        "out vec4 c;\n"
        "void main() {\n";
    for (int a = 0; a < 8; ++a)
        s += "    vec4 a" + std::to_string(a) + " = vec4(uv, uv.yx) + float(" + std::to_string(a) +
             ");\n";
    for (int r = 0; r < 32; ++r)
        for (int a = 0; a < 8; ++a) {
            const std::string v = "a" + std::to_string(a);
            s += "    " + v + " = " + v + " * m + n;\n";
        }
    s += "    c = (a0 + a1 + a2 + a3 + a4 + a5 + a6 + a7) * 0.125;\n}\n";
    return s;
}

std::string sfu_fs() {
    std::string s =
        "#version 330 core\n"
        "in vec2 uv;\n"
        "out vec4 c;\n"
        "void main() {\n";
    for (int a = 0; a < 8; ++a)
        s +=
            "    float a" + std::to_string(a) + " = uv.x + float(" + std::to_string(a + 1) + ");\n";
    for (int r = 0; r < 16; ++r)
        for (int a = 0; a < 8; ++a) {
            const std::string v = "a" + std::to_string(a);
            s += "    " + v + " = inversesqrt(" + v + ");\n";
        }
    s += "    c = vec4(a0 + a1 + a2 + a3, a4 + a5 + a6 + a7, 0.0, 1.0);\n}\n";
    return s;
}

// `reads` dependent texelFetch of a 16x16 texture whose texels point at others.
std::string chain_fs(int reads) {
    return "#version 330 core\n"
           "uniform sampler2D t;\n"
           "out vec4 c;\n"
           "void main() {\n"
           "    ivec2 p = ivec2(gl_FragCoord.xy) % 16;\n"
           "    for (int k = 0; k < " +
           std::to_string(reads) +
           "; ++k) p = ivec2(texelFetch(t, p, 0).xy * 255.0 + 0.5) % 16;\n"
           "    c = vec4(vec2(p) / 16.0, 0.0, 1.0);\n"
           "}\n";
}

GLuint program(const char* vs, const char* fs) {
    return scene::program(vs, fs);
}

GLuint quad_vao() {
    static const GLfloat quad[] = {-1, -1, 1, -1, 1, 1, -1, -1, 1, 1, -1, 1};
    GLuint vao, vbo;
    glGenVertexArrays(1, &vao);
    glBindVertexArray(vao);
    glGenBuffers(1, &vbo);
    glBindBuffer(GL_ARRAY_BUFFER, vbo);
    glBufferData(GL_ARRAY_BUFFER, sizeof quad, quad, GL_STATIC_DRAW);
    glVertexAttribPointer(0, 2, GL_FLOAT, GL_FALSE, 0, nullptr);
    glEnableVertexAttribArray(0);
    return vao;
}

// An RGBA8 texture of w x h texels from `texels` (nullptr: zeros, which
// compress in the capture).
GLuint texture(int w, int h, const GLubyte* texels, GLenum min, GLenum mag, bool mipmaps) {
    GLuint t;
    glGenTextures(1, &t);
    glBindTexture(GL_TEXTURE_2D, t);
    std::vector<GLubyte> zeros;
    if (!texels) {
        zeros.assign(size_t(w) * size_t(h) * 4, 0);
        texels = zeros.data();
    }
    glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA8, w, h, 0, GL_RGBA, GL_UNSIGNED_BYTE, texels);
    if (mipmaps) glGenerateMipmap(GL_TEXTURE_2D);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GLint(min));
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GLint(mag));
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_REPEAT);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_REPEAT);
    return t;
}

// 16x16 texels of hashed colours.
std::vector<GLubyte> pattern() {
    std::vector<GLubyte> t(16 * 16 * 4);
    for (size_t i = 0; i < t.size(); ++i) t[i] = GLubyte(scene::hash(unsigned(i) + 7u) * 255.0f);
    return t;
}

}  // namespace

int main(int argc, char** argv) {
    scene::program_name = "microbench";
    if (argc < 2) die("usage: microbench MODE [FRAMES] [WIDTH HEIGHT]");
    const std::string mode = argv[1];
    const int frames = argc > 2 ? atoi(argv[2]) : 3;
    const int width = argc > 4 ? atoi(argv[3]) : 128, height = argc > 4 ? atoi(argv[4]) : 128;
    const bool depth_mode = mode == "depth" || mode == "reject";
    const scene::Window window = scene::egl_window(width, height, true, 3, 3, depth_mode ? 24 : 0);

    // What a frame draws, set up once.
    std::vector<GLuint> progs;
    GLuint mesh_vao = 0;
    GLsizei mesh_count = 0;
    const bool texel_mode = mode.rfind("tex-", 0) == 0;
    const bool lines_mode = mode == "l1" || mode == "l2" || mode == "l2-large" || mode == "dram";
    const GLuint quad = quad_vao();
    if (mode == "fill" || mode == "blend" || mode == "depth" || mode == "reject") {
        progs.push_back(program(kQuadVs, kColourFs));
    } else if (texel_mode) {
        progs.push_back(program(kQuadVs, kLookupFs));
        const std::vector<GLubyte> p = pattern();
        const std::string f = mode.substr(4);
        if (f == "nearest")
            texture(16, 16, p.data(), GL_NEAREST, GL_NEAREST, false);
        else if (f == "bilinear")
            texture(16, 16, p.data(), GL_LINEAR, GL_LINEAR, false);
        else if (f == "trilinear" || f == "aniso")
            texture(16, 16, p.data(), GL_LINEAR_MIPMAP_LINEAR, GL_LINEAR, true);
        else
            die("unknown texture filter mode");
        if (f == "aniso") glTexParameterf(GL_TEXTURE_2D, GL_TEXTURE_MAX_ANISOTROPY, 16.0f);
    } else if (lines_mode) {
        progs.push_back(program(kQuadVs, mode == "l1" ? kL1Fs : kLinesFs));
        // 1 KiB: 16x16; 24 KiB: 64x96; 256 KiB: 256x256; 8 MiB: 1024x2048 (RGBA8).
        const int w = mode == "l1" ? 16 : mode == "l2" ? 64 : mode == "l2-large" ? 256 : 1024;
        const int h = mode == "l1" ? 16 : mode == "l2" ? 96 : mode == "l2-large" ? 256 : 2048;
        texture(w, h, nullptr, GL_NEAREST, GL_NEAREST, false);
        glUseProgram(progs[0]);
        glUniform1i(glGetUniformLocation(progs[0], "tiles"), w * h / 64);
        glUniform1i(glGetUniformLocation(progs[0], "tiles_x"), w / 8);
        glUniform1i(glGetUniformLocation(progs[0], "width"), width);
    } else if (mode == "alu" || mode == "sfu") {
        const std::string fs = mode == "alu" ? alu_fs() : sfu_fs();
        progs.push_back(program(kQuadVs, fs.c_str()));
        if (mode == "alu") {
            glUseProgram(progs[0]);
            glUniform4f(glGetUniformLocation(progs[0], "m"), 0.999f, 1.001f, 0.998f, 1.002f);
            glUniform4f(glGetUniformLocation(progs[0], "n"), 0.001f, 0.002f, 0.003f, 0.004f);
        }
    } else if (mode == "latency") {
        progs.push_back(program(kQuadVs, chain_fs(16).c_str()));
        progs.push_back(program(kQuadVs, chain_fs(48).c_str()));
        // Each texel points at a pseudo-random other texel.
        std::vector<GLubyte> t(16 * 16 * 4);
        for (int i = 0; i < 256; ++i) {
            t[size_t(i) * 4] = GLubyte(scene::hash(unsigned(i)) * 16.0f);
            t[size_t(i) * 4 + 1] = GLubyte(scene::hash(unsigned(i) + 1000u) * 16.0f);
            t[size_t(i) * 4 + 3] = 255;
        }
        texture(16, 16, t.data(), GL_NEAREST, GL_NEAREST, false);
    } else if (mode == "triangles" || mode == "vertices") {
        const bool setup = mode == "triangles";
        progs.push_back(setup ? program(kSetupVs, kSetupFs) : program(kMeshVs, kMeshFs));
        std::vector<GLfloat> v;
        if (setup) {
            // One triangle a pixel of the 32x32 at the bottom left, a third
            // of a pixel across and clear of the pixel's centre: each is set
            // up and covers nothing (3072 vertices, 24 KiB).
            const float ux = 2.0f / float(width), uy = 2.0f / float(height);
            for (int y = 0; y < 32; ++y)
                for (int x = 0; x < 32; ++x) {
                    const float px = -1.0f + (float(x) + 0.1f) * ux;
                    const float py = -1.0f + (float(y) + 0.1f) * uy;
                    v.insert(v.end(), {px, py, px + 0.3f * ux, py, px, py + 0.3f * uy});
                }
        } else {
            // 384 vertices (12 KiB) in triangles right of the view (x from 2
            // to 3): clipping rejects them all.
            for (int i = 0; i < 384; ++i)
                v.insert(v.end(),
                         {2.0f + scene::hash(unsigned(i)), scene::hash(unsigned(i) + 9999u), 0.0f,
                          1.0f, 0.5f, 0.5f, 0.5f, 1.0f});
        }
        // Drawn as arrays: no index buffer to share the L2 with.
        const GLuint floats = setup ? 2 : 8;
        GLuint vbo;
        glGenVertexArrays(1, &mesh_vao);
        glBindVertexArray(mesh_vao);
        glGenBuffers(1, &vbo);
        glBindBuffer(GL_ARRAY_BUFFER, vbo);
        glBufferData(GL_ARRAY_BUFFER, GLsizeiptr(v.size() * sizeof(GLfloat)), v.data(),
                     GL_STATIC_DRAW);
        glVertexAttribPointer(0, setup ? 2 : 4, GL_FLOAT, GL_FALSE,
                              GLsizei(floats * sizeof(GLfloat)), nullptr);
        glEnableVertexAttribArray(0);
        if (!setup) {
            glVertexAttribPointer(1, 4, GL_FLOAT, GL_FALSE, 8 * sizeof(GLfloat),
                                  (const void*)(4 * sizeof(GLfloat)));
            glEnableVertexAttribArray(1);
        }
        mesh_count = GLsizei(v.size() / floats);
    } else {
        die("unknown mode (fill, blend, depth, reject, tex-nearest, tex-bilinear, tex-trilinear, "
            "tex-aniso, triangles, vertices, alu, sfu, l1, l2, l2-large, dram, latency)");
    }

    // The texture modes' coordinates: magnified (nearest, bilinear: a texel
    // covers 8x8 pixels), minified by sqrt(2) (trilinear: lambda 0.5, between
    // levels 0 and 1) or 4:1 anisotropic (aniso: 4 probes along x).
    float sx = 1, sy = 1;
    if (texel_mode) {
        const std::string f = mode.substr(4);
        if (f == "trilinear") sx = sy = float(width) * 1.41421356f / 16.0f;
        if (f == "aniso") sx = float(width) * 4.0f / 16.0f, sy = float(height) / 16.0f;
    }
    for (GLuint p : progs) {
        glUseProgram(p);
        glUniform2f(glGetUniformLocation(p, "scale"), sx, sy);
        glUniform1i(glGetUniformLocation(p, "t"), 0);
    }

    for (int f = 0; f < frames; ++f) {
        glDisable(GL_DEPTH_TEST);
        glDisable(GL_BLEND);
        glColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
        glClearColor(0.2f, 0.2f, 0.2f, 1.0f);
        glClearDepth(1.0);
        glClear(GL_COLOR_BUFFER_BIT | (depth_mode ? GL_DEPTH_BUFFER_BIT : 0));
        if (f == 0) {
            eglSwapBuffers(window.display, window.surface);
            continue;
        }
        glUseProgram(progs[0]);
        const GLint depth = glGetUniformLocation(progs[0], "depth");
        if (mode == "fill" || mode == "blend") {
            if (mode == "blend") {
                glEnable(GL_BLEND);
                glBlendFunc(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA);
            }
            glBindVertexArray(quad);
            glUniform1f(depth, 0.0f);
            for (int k = 0; k < 16; ++k) glDrawArrays(GL_TRIANGLES, 0, 6);
        } else if (mode == "depth" || mode == "reject") {
            glEnable(GL_DEPTH_TEST);
            glDepthFunc(GL_LESS);
            glBindVertexArray(quad);
            if (mode == "reject") {
                glUniform1f(depth, -0.9f);
                glDrawArrays(GL_TRIANGLES, 0, 6);
            } else {
                glColorMask(GL_FALSE, GL_FALSE, GL_FALSE, GL_FALSE);
            }
            for (int k = 0; k < 16; ++k) {
                glUniform1f(depth, mode == "reject" ? 0.5f : 0.9f - 0.1f * float(k));
                glDrawArrays(GL_TRIANGLES, 0, 6);
            }
        } else if (mode == "triangles" || mode == "vertices") {
            glBindVertexArray(mesh_vao);
            for (int k = 0; k < 16; ++k) glDrawArrays(GL_TRIANGLES, 0, mesh_count);
        } else {
            glBindVertexArray(quad);
            for (GLuint p : progs) {
                glUseProgram(p);
                glDrawArrays(GL_TRIANGLES, 0, 6);
            }
        }
        eglSwapBuffers(window.display, window.surface);
    }
    scene::close_window(window);
    return 0;
}
