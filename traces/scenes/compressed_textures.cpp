/* Compressed textures: every block-compressed format the simulator decodes,
 * and a textured scene stored as RGBA8, DXT1 or DXT5 for the bandwidth
 * study (docs/studies/compressed-textures.md). OpenGL 4.5 core on an X11
 * window through EGL (captured by traces/capture.sh under Xvfb).
 *
 *   compressed_textures MODE [FRAMES] [WIDTH HEIGHT]
 *
 * Frame 0 is a plain grey clear (the first frame shown in a new X11 EGL
 * window replays blank); every later frame is the same. Modes:
 *
 *   formats    a 32x32 texture of pseudo-random blocks in each of 26 formats
 *              (S3TC and its sRGB forms, RGTC, BPTC, ETC2 / EAC), drawn
 *              texel for pixel with GL_NEAREST in a grid of 8x4 tiles
 *              (256x128): any 8 or 16 bytes are a block of these formats,
 *              so random blocks reach every mode of every format. Signed
 *              formats are shown as 0.45 v + 0.52 and BC6H as fract(0.37 v)
 *              so that their whole range lands in the frame, and the sRGB
 *              formats undecoded (GL_SKIP_DECODE_EXT), as stored.
 *   mipmapped  the same formats with a random block chain down to 1x1,
 *              drawn minified and tilted with GL_LINEAR_MIPMAP_LINEAR (BC6H
 *              shown as 0.5 v / (1 + |v|) + 0.5).
 *   rgba8, dxt1, dxt5
 *              a plane in perspective with a 512x512 mipmapped texture of a
 *              smooth pattern across it (at 512x384 its near half reads level
 *              0 and the far half the smaller levels), trilinear, uploaded as
 *              RGBA8 or compressed here (bounding-box endpoints, nearest
 *              palette entry) as DXT1 or DXT5.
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

#include <algorithm>
#include <string>
#include <vector>

#include "scene_common.hpp"

using scene::die;

namespace {

struct Fmt {
    GLenum internal;
    int block_bytes;
    int show;  // 0: as sampled, 1: signed (0.45 v + 0.52), 2: float (fract(0.37 v))
    bool srgb;
};

const Fmt kFormats[] = {
    {0x83F0, 8, 0, false},  {0x83F1, 8, 0, false},
    {0x83F2, 16, 0, false}, {0x83F3, 16, 0, false},  // S3TC
    {0x8C4C, 8, 0, true},   {0x8C4D, 8, 0, true},
    {0x8C4E, 16, 0, true},  {0x8C4F, 16, 0, true},  // S3TC sRGB
    {0x8DBB, 8, 0, false},  {0x8DBC, 8, 1, false},
    {0x8DBD, 16, 0, false}, {0x8DBE, 16, 1, false},  // RGTC
    {0x8E8C, 16, 0, false}, {0x8E8D, 16, 0, true},
    {0x8E8E, 16, 2, false}, {0x8E8F, 16, 2, false},  // BPTC
    {0x9274, 8, 0, false},  {0x9275, 8, 0, true},
    {0x9276, 8, 0, false},  {0x9277, 8, 0, true},   // ETC2
    {0x9278, 16, 0, false}, {0x9279, 16, 0, true},  // ETC2 + EAC alpha
    {0x9270, 8, 0, false},  {0x9271, 8, 1, false},
    {0x9272, 16, 0, false}, {0x9273, 16, 1, false},  // EAC
};
constexpr int kNumFormats = sizeof(kFormats) / sizeof(kFormats[0]);

const char* kQuadVs =
    "#version 450 core\n"
    "layout(location = 0) in vec2 pos;\n"
    "layout(location = 1) in vec2 tc;\n"
    "out vec2 uv;\n"
    "void main() { uv = tc; gl_Position = vec4(pos, 0.0, 1.0); }\n";

const char* kShowFs =
    "#version 450 core\n"
    "uniform sampler2D t;\n"
    "uniform int show;\n"
    "in vec2 uv;\n"
    "out vec4 c;\n"
    "void main() {\n"
    "    vec4 v = texture(t, uv);\n"
    "    if (show == 1) v = vec4(v.rgb * 0.45 + 0.52, v.a);\n"
    "    if (show == 2) v = vec4(fract(v.rgb * 0.37), v.a);\n"
    "    if (show == 3) v = vec4(v.rgb / (1.0 + abs(v.rgb)) * 0.5 + 0.5, v.a);\n"
    "    c = v;\n"
    "}\n";

const char* kPlaneVs =
    "#version 450 core\n"
    "layout(location = 0) in vec2 pos;\n"
    "uniform mat4 vp;\n"
    "out vec2 uv;\n"
    "void main() { uv = pos * 0.5 + 0.5; gl_Position = vp * vec4(pos.x, 0.0, pos.y, 1.0); }\n";

const char* kPlaneFs =
    "#version 450 core\n"
    "uniform sampler2D t;\n"
    "in vec2 uv;\n"
    "out vec4 c;\n"
    "void main() { c = texture(t, uv); }\n";

// Pseudo-random bytes, the same on every run.
std::vector<GLubyte> random_bytes(size_t n, unsigned seed) {
    std::vector<GLubyte> b(n);
    for (size_t i = 0; i < n; ++i)
        b[i] = GLubyte(scene::hash(unsigned(i) * 2654435761u + seed) * 256.0f);
    return b;
}

GLuint texture_of(const Fmt& f, int size, bool mipmaps, unsigned seed) {
    GLuint t;
    glGenTextures(1, &t);
    glBindTexture(GL_TEXTURE_2D, t);
    int level = 0;
    for (int s = size; s >= 1; s /= 2, ++level) {
        const int blocks = (s + 3) / 4;
        const std::vector<GLubyte> data =
            random_bytes(size_t(blocks * blocks * f.block_bytes), seed + unsigned(level) * 977u);
        glCompressedTexImage2D(GL_TEXTURE_2D, level, f.internal, s, s, 0, GLsizei(data.size()),
                               data.data());
        if (!mipmaps) break;
    }
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER,
                    mipmaps ? GL_LINEAR_MIPMAP_LINEAR : GL_NEAREST);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, mipmaps ? GL_LINEAR : GL_NEAREST);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAX_LEVEL, mipmaps ? level - 1 : 0);
    // Unfiltered, the sRGB formats show their stored values
    // (EXT_texture_sRGB_decode): the frame then shows the decoder alone.
    if (f.srgb && !mipmaps) glTexParameteri(GL_TEXTURE_2D, 0x8A48, 0x8A4A);
    if (glGetError() != GL_NO_ERROR) die("a compressed texture was refused");
    return t;
}

// ---- the study's texture: a smooth pattern and its BC1 / BC3 encodings ----

void pattern_rgba(int size, int level, std::vector<GLubyte>& out) {
    out.assign(size_t(size) * size_t(size) * 4, 0);
    const float k = float(1 << level) / 512.0f;
    for (int y = 0; y < size; ++y)
        for (int x = 0; x < size; ++x) {
            const float u = (float(x) + 0.5f) * k, v = (float(y) + 0.5f) * k;
            const float r = 0.5f + 0.5f * std::sin(u * 37.0f + 3.0f * std::sin(v * 11.0f));
            const float g = 0.5f + 0.5f * std::sin(v * 29.0f + 2.0f * std::cos(u * 13.0f));
            const float b = 0.5f + 0.5f * std::sin((u + v) * 17.0f);
            const float a = 0.5f + 0.5f * std::cos((u - v) * 23.0f);
            GLubyte* p = &out[(size_t(y) * size_t(size) + size_t(x)) * 4];
            p[0] = GLubyte(r * 255.0f + 0.5f);
            p[1] = GLubyte(g * 255.0f + 0.5f);
            p[2] = GLubyte(b * 255.0f + 0.5f);
            p[3] = GLubyte(a * 255.0f + 0.5f);
        }
}

unsigned to565(const float c[3]) {
    auto q = [](float v, int bits) {
        return unsigned(std::lround(std::clamp(v, 0.0f, 255.0f) / 255.0f * float((1 << bits) - 1)));
    };
    return q(c[0], 5) << 11 | q(c[1], 6) << 5 | q(c[2], 5);
}
void from565(unsigned c, float out[3]) {
    const unsigned r = c >> 11 & 31, g = c >> 5 & 63, b = c & 31;
    out[0] = float(r << 3 | r >> 2), out[1] = float(g << 2 | g >> 4),
    out[2] = float(b << 3 | b >> 2);
}

// A 4x4 block's colours (16 RGBA texels) as a four-colour S3TC block.
void encode_colors(const GLubyte* px, GLubyte* out) {
    float lo[3] = {255, 255, 255}, hi[3] = {0, 0, 0};
    for (int i = 0; i < 16; ++i)
        for (int c = 0; c < 3; ++c) {
            lo[c] = std::min(lo[c], float(px[i * 4 + c]));
            hi[c] = std::max(hi[c], float(px[i * 4 + c]));
        }
    unsigned c0 = to565(hi), c1 = to565(lo);
    if (c0 < c1) std::swap(c0, c1);
    float pal[4][3];
    from565(c0, pal[0]);
    from565(c1, pal[1]);
    for (int c = 0; c < 3; ++c) {
        pal[2][c] = (2 * pal[0][c] + pal[1][c]) / 3;
        pal[3][c] = (pal[0][c] + 2 * pal[1][c]) / 3;
    }
    unsigned codes = 0;
    if (c0 != c1)
        for (int i = 0; i < 16; ++i) {
            int best = 0;
            float bd = 1e30f;
            for (int k = 0; k < 4; ++k) {
                float d = 0;
                for (int c = 0; c < 3; ++c)
                    d += (pal[k][c] - px[i * 4 + c]) * (pal[k][c] - px[i * 4 + c]);
                if (d < bd) bd = d, best = k;
            }
            codes |= unsigned(best) << (2 * i);
        }
    out[0] = GLubyte(c0), out[1] = GLubyte(c0 >> 8), out[2] = GLubyte(c1),
    out[3] = GLubyte(c1 >> 8);
    for (int k = 0; k < 4; ++k) out[4 + k] = GLubyte(codes >> (8 * k));
}

// The block's alpha as DXT5's eight-value interpolated alpha.
void encode_alpha(const GLubyte* px, GLubyte* out) {
    int a0 = 0, a1 = 255;
    for (int i = 0; i < 16; ++i)
        a0 = std::max(a0, int(px[i * 4 + 3])), a1 = std::min(a1, int(px[i * 4 + 3]));
    unsigned long long codes = 0;
    if (a0 > a1)
        for (int i = 0; i < 16; ++i) {
            int best = 0, bd = 1 << 30;
            for (int k = 0; k < 8; ++k) {
                const int v = k == 0 ? a0 : k == 1 ? a1 : ((8 - k) * a0 + (k - 1) * a1) / 7;
                const int d = std::abs(v - int(px[i * 4 + 3]));
                if (d < bd) bd = d, best = k;
            }
            codes |= (unsigned long long)best << (3 * i);
        }
    out[0] = GLubyte(a0), out[1] = GLubyte(a1);
    for (int k = 0; k < 6; ++k) out[2 + k] = GLubyte(codes >> (8 * k));
}

GLuint study_texture(const std::string& mode) {
    GLuint t;
    glGenTextures(1, &t);
    glBindTexture(GL_TEXTURE_2D, t);
    std::vector<GLubyte> rgba;
    int level = 0;
    for (int s = 512; s >= 1; s /= 2, ++level) {
        pattern_rgba(s, level, rgba);
        if (mode == "rgba8") {
            glTexImage2D(GL_TEXTURE_2D, level, GL_RGBA8, s, s, 0, GL_RGBA, GL_UNSIGNED_BYTE,
                         rgba.data());
            continue;
        }
        const bool dxt5 = mode == "dxt5";
        const int blocks = (s + 3) / 4, bytes = dxt5 ? 16 : 8;
        std::vector<GLubyte> data(size_t(blocks) * size_t(blocks) * size_t(bytes));
        for (int by = 0; by < blocks; ++by)
            for (int bx = 0; bx < blocks; ++bx) {
                GLubyte px[64];
                for (int i = 0; i < 16; ++i) {
                    const int x = std::min(bx * 4 + i % 4, s - 1),
                              y = std::min(by * 4 + i / 4, s - 1);
                    std::memcpy(px + i * 4, &rgba[(size_t(y) * size_t(s) + size_t(x)) * 4], 4);
                }
                GLubyte* out = &data[(size_t(by) * size_t(blocks) + size_t(bx)) * size_t(bytes)];
                if (dxt5) encode_alpha(px, out);
                encode_colors(px, out + (dxt5 ? 8 : 0));
            }
        glCompressedTexImage2D(GL_TEXTURE_2D, level, dxt5 ? 0x83F3 : 0x83F0, s, s, 0,
                               GLsizei(data.size()), data.data());
    }
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR_MIPMAP_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_REPEAT);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_REPEAT);
    if (glGetError() != GL_NO_ERROR) die("the study texture was refused");
    return t;
}

GLuint vao_of(const std::vector<GLfloat>& v, int floats) {
    GLuint vao, vbo;
    glGenVertexArrays(1, &vao);
    glBindVertexArray(vao);
    glGenBuffers(1, &vbo);
    glBindBuffer(GL_ARRAY_BUFFER, vbo);
    glBufferData(GL_ARRAY_BUFFER, GLsizeiptr(v.size() * sizeof(GLfloat)), v.data(), GL_STATIC_DRAW);
    glVertexAttribPointer(0, 2, GL_FLOAT, GL_FALSE, GLsizei(floats * sizeof(GLfloat)), nullptr);
    glEnableVertexAttribArray(0);
    if (floats == 4) {
        glVertexAttribPointer(1, 2, GL_FLOAT, GL_FALSE, 4 * sizeof(GLfloat),
                              (const void*)(2 * sizeof(GLfloat)));
        glEnableVertexAttribArray(1);
    }
    return vao;
}

}  // namespace

int main(int argc, char** argv) {
    scene::program_name = "compressed_textures";
    if (argc < 2) die("usage: compressed_textures MODE [FRAMES] [WIDTH HEIGHT]");
    const std::string mode = argv[1];
    const int frames = argc > 2 ? atoi(argv[2]) : 3;
    const int width = argc > 4 ? atoi(argv[3]) : 256, height = argc > 4 ? atoi(argv[4]) : 128;
    const scene::Window window = scene::egl_window(width, height, true, 4, 5, 0);
    const bool grid = mode == "formats" || mode == "mipmapped";
    if (!grid && mode != "rgba8" && mode != "dxt1" && mode != "dxt5")
        die("unknown mode (formats, mipmapped, rgba8, dxt1, dxt5)");

    GLuint prog, vao;
    std::vector<GLuint> textures;
    GLsizei count = 6;
    if (grid) {
        prog = scene::program(kQuadVs, kShowFs);
        // Tile i at column i % 8, row i / 8, each a 2/8 x 2/4 of the view:
        // 32x32 pixels at 256x128. Mipmapped tiles show a 64x64 texture
        // tilted (its far edge narrower) and repeated 2.5 times: minified.
        std::vector<GLfloat> v;
        for (int i = 0; i < kNumFormats; ++i) {
            const float x0 = -1.0f + 0.25f * float(i % 8), y0 = 1.0f - 0.5f * float(i / 8 + 1);
            const float x1 = x0 + 0.25f, y1 = y0 + 0.5f;
            const float in = mode == "mipmapped" ? 0.08f : 0.0f,
                        r = mode == "mipmapped" ? 2.5f : 1.0f;
            const float q[6][4] = {{x0, y0, 0, 0}, {x1, y0, r, 0},      {x1 - in, y1, r, r},
                                   {x0, y0, 0, 0}, {x1 - in, y1, r, r}, {x0 + in, y1, 0, r}};
            for (const auto& p : q) v.insert(v.end(), p, p + 4);
        }
        vao = vao_of(v, 4);
        for (int i = 0; i < kNumFormats; ++i)
            textures.push_back(texture_of(kFormats[i], mode == "mipmapped" ? 64 : 32,
                                          mode == "mipmapped", 1000u * unsigned(i + 1)));
    } else {
        prog = scene::program(kPlaneVs, kPlaneFs);
        const std::vector<GLfloat> v = {-1, -1, 1, -1, 1, 1, -1, -1, 1, 1, -1, 1};
        vao = vao_of(v, 2);
        textures.push_back(study_texture(mode));
        float vp[16];
        scene::look_down(vp, 0.6f, float(width) / float(height), 0.05f, 20.0f, 0.35f, 1.1f);
        glUseProgram(prog);
        glUniformMatrix4fv(glGetUniformLocation(prog, "vp"), 1, GL_FALSE, vp);
    }
    glUseProgram(prog);
    glUniform1i(glGetUniformLocation(prog, "t"), 0);
    const GLint show = glGetUniformLocation(prog, "show");

    for (int f = 0; f < frames; ++f) {
        glClearColor(0.2f, 0.2f, 0.2f, 1.0f);
        glClear(GL_COLOR_BUFFER_BIT);
        if (f > 0) {
            glBindVertexArray(vao);
            if (grid) {
                for (int i = 0; i < kNumFormats; ++i) {
                    glBindTexture(GL_TEXTURE_2D, textures[size_t(i)]);
                    // Filtered, BC6H shows smoothly: v / (1 + |v|).
                    const int sh = kFormats[i].show;
                    glUniform1i(show, sh == 2 && mode == "mipmapped" ? 3 : sh);
                    glDrawArrays(GL_TRIANGLES, i * 6, count);
                }
            } else {
                glBindTexture(GL_TEXTURE_2D, textures[0]);
                glDrawArrays(GL_TRIANGLES, 0, count);
            }
        }
        eglSwapBuffers(window.display, window.surface);
    }
    return 0;
}
