/* A receding, textured ground plane under one texture filter, for the
 * texture-filtering study: how many texels, probes, cache lines and DRAM
 * bytes each filter costs. OpenGL ES 2.0 with EXT_texture_filter_anisotropic,
 * on an X11 window through EGL (captured by traces/capture.sh under Xvfb).
 *
 *   texture_filtering MODE [FRAMES] [WIDTH HEIGHT]
 *   MODE: nearest | bilinear | trilinear | aniso2 | aniso4 | aniso8 | aniso16
 *
 * bilinear is LINEAR_MIPMAP_NEAREST, trilinear LINEAR_MIPMAP_LINEAR, anisoN
 * trilinear with GL_TEXTURE_MAX_ANISOTROPY_EXT = N; nearest is
 * NEAREST_MIPMAP_NEAREST. Frame 0 is a plain clear (the first frame shown in
 * a new X11 EGL window replays blank; see traces/reference-notes.tsv); the
 * camera moves forward a fixed step each frame after it. Nothing depends on
 * the clock, so every run draws the same frames. */
#include <EGL/egl.h>
#include <GLES2/gl2.h>
#include <GLES2/gl2ext.h>
#include <X11/Xlib.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "scene_common.hpp"

using scene::die;
using scene::hash;
using scene::mul;
using scene::shader;

#ifndef GL_TEXTURE_MAX_ANISOTROPY_EXT
#define GL_TEXTURE_MAX_ANISOTROPY_EXT 0x84FE
#endif

/* Column-major 4x4: a perspective projection times a view looking down -z
 * from height h, pitched down by `pitch` radians, at depth offset z0. */
static void mvp(float* m, float aspect, float h, float pitch, float z0) {
    const float f = 1.0f / tanf(0.5f * 1.0f), n = 0.1f, fa = 200.0f;
    float p[16] = {
        f / aspect, 0, 0, 0, 0, f, 0, 0, 0, 0, (fa + n) / (n - fa), -1, 0, 0, 2 * fa * n / (n - fa),
        0};
    const float c = cosf(pitch), s = sinf(pitch);
    /* view = rotate_x(pitch) * translate(0, -h, -z0) */
    float v[16] = {1, 0, 0, 0, 0, c, -s, 0, 0, s, c, 0, 0, -h * c - z0 * s, h * s - z0 * c, 1};
    for (int col = 0; col < 4; ++col)
        for (int row = 0; row < 4; ++row) {
            float acc = 0;
            for (int k = 0; k < 4; ++k) acc += p[k * 4 + row] * v[col * 4 + k];
            m[col * 4 + row] = acc;
        }
}

int main(int argc, char** argv) {
    scene::program_name = "texture_filtering";
    if (argc < 2) die("usage: texture_filtering MODE [FRAMES] [WIDTH HEIGHT]");
    const char* mode = argv[1];
    const int frames = argc > 2 ? atoi(argv[2]) : 4;
    const int width = argc > 4 ? atoi(argv[3]) : 160, height = argc > 4 ? atoi(argv[4]) : 120;
    GLenum min_filter = GL_LINEAR_MIPMAP_LINEAR, mag_filter = GL_LINEAR;
    float aniso = 1.0f;
    if (!strcmp(mode, "nearest")) {
        min_filter = GL_NEAREST_MIPMAP_NEAREST;
        mag_filter = GL_NEAREST;
    } else if (!strcmp(mode, "bilinear")) {
        min_filter = GL_LINEAR_MIPMAP_NEAREST;
    } else if (!strcmp(mode, "trilinear")) {
    } else if (!strncmp(mode, "aniso", 5)) {
        aniso = (float)atoi(mode + 5);
        if (aniso < 2) die("anisoN needs N >= 2");
    } else {
        die("MODE: nearest, bilinear, trilinear, aniso2, aniso4, aniso8 or aniso16");
    }

    const scene::Window window = scene::egl_window(width, height, false, 2, 0, 16);
    EGLDisplay ed = window.display;
    EGLSurface surf = window.surface;
    if (aniso > 1 &&
        !strstr((const char*)glGetString(GL_EXTENSIONS), "GL_EXT_texture_filter_anisotropic"))
        die("GL_EXT_texture_filter_anisotropic is not available");

    const char* vs =
        "attribute vec2 ground;\n"
        "uniform mat4 mvp;\n"
        "varying vec2 uv;\n"
        "void main() {\n"
        "    uv = ground * 0.25;\n"
        "    gl_Position = mvp * vec4(ground.x, 0.0, ground.y, 1.0);\n"
        "}\n";
    const char* fs =
        "precision mediump float;\n"
        "uniform sampler2D tex;\n"
        "varying vec2 uv;\n"
        "void main() { gl_FragColor = texture2D(tex, uv); }\n";
    GLuint prog = glCreateProgram();
    glAttachShader(prog, shader(GL_VERTEX_SHADER, vs));
    glAttachShader(prog, shader(GL_FRAGMENT_SHADER, fs));
    glBindAttribLocation(prog, 0, "ground");
    glLinkProgram(prog);
    GLint linked = 0;
    glGetProgramiv(prog, GL_LINK_STATUS, &linked);
    if (!linked) die("program did not link");
    glUseProgram(prog);

    /* A 256x256 texture with detail at every scale: a checkerboard of 8x8
     * texel cells with a hashed tint per cell and fine stripes. */
    constexpr int T = 256;
    static unsigned char texels[T * T * 4];
    for (int y = 0; y < T; ++y)
        for (int x = 0; x < T; ++x) {
            unsigned h = (unsigned)(x / 8) * 73856093u ^ (unsigned)(y / 8) * 19349663u;
            h ^= h >> 13;
            h *= 0x5bd1e995u;
            const int check = ((x / 8) + (y / 8)) & 1;
            const int stripe = (x + y) % 4 == 0;
            unsigned char* t = &texels[(y * T + x) * 4];
            t[0] = (unsigned char)(check ? 230 : 40 + (h & 63));
            t[1] = (unsigned char)(check ? 200u - (unsigned)stripe * 60u : 60u + ((h >> 8) & 63u));
            t[2] = (unsigned char)(check ? 120 : 90 + ((h >> 16) & 127));
            t[3] = 255;
        }
    GLuint tex;
    glGenTextures(1, &tex);
    glBindTexture(GL_TEXTURE_2D, tex);
    glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA, T, T, 0, GL_RGBA, GL_UNSIGNED_BYTE, texels);
    glGenerateMipmap(GL_TEXTURE_2D);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, (GLint)min_filter);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, (GLint)mag_filter);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_REPEAT);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_REPEAT);
    if (aniso > 1) glTexParameterf(GL_TEXTURE_2D, GL_TEXTURE_MAX_ANISOTROPY_EXT, aniso);
    glUniform1i(glGetUniformLocation(prog, "tex"), 0);

    /* The ground: x in [-20, 20], z from -0.5 to -120 (a strip of the plane). */
    const GLfloat ground[] = {-20, -0.5f, 20, -0.5f, -20, -120, 20, -120};
    GLuint vbo;
    glGenBuffers(1, &vbo);
    glBindBuffer(GL_ARRAY_BUFFER, vbo);
    glBufferData(GL_ARRAY_BUFFER, sizeof ground, ground, GL_STATIC_DRAW);
    glVertexAttribPointer(0, 2, GL_FLOAT, GL_FALSE, 0, 0);
    glEnableVertexAttribArray(0);
    const GLint mvp_loc = glGetUniformLocation(prog, "mvp");
    glViewport(0, 0, width, height);
    glEnable(GL_DEPTH_TEST);

    for (int f = 0; f < frames; ++f) {
        glClearColor(f == 0 ? 0.0f : 0.45f, f == 0 ? 0.0f : 0.6f, f == 0 ? 0.0f : 0.85f, 1.0f);
        glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
        if (f > 0) {
            float m[16];
            mvp(m, (float)width / (float)height, 1.2f, 0.12f, -0.37f * (float)f);
            glUniformMatrix4fv(mvp_loc, 1, GL_FALSE, m);
            glDrawArrays(GL_TRIANGLE_STRIP, 0, 4);
        }
        eglSwapBuffers(ed, surf);
    }
    scene::close_window(window);
    return 0;
}
