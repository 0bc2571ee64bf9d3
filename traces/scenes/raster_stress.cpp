/* Clipping and rasterization stress, one case per frame, for the stability
 * suite: where clipping and rasterization methods break down. OpenGL ES 2.0
 * on an X11 window through EGL (captured by traces/capture.sh under Xvfb).
 *
 *   raster_stress [WIDTH HEIGHT]
 *
 * Frame 0  a plain grey clear (the first frame shown in a new X11 EGL window
 *          replays blank; see traces/reference-notes.tsv).
 * Frame 1  near plane: a perspective fan of large triangles around the eye,
 *          each with vertices behind it (w < 0) and in front, so that
 *          clipping against the near plane must cut every one.
 * Frame 2  guard band: triangles whose vertices lie 1e3 to 1e6 times the
 *          viewport beyond its edges (far past any guard band), each
 *          covering a wedge of the window.
 * Frame 3  slivers: a fan of 600 triangles a fraction of a pixel wide,
 *          meeting at one point, drawn with additive blending: a pixel lit
 *          twice or missed shows.
 * Frame 4  a dense watertight mesh: a 96 x 72 grid of jittered vertices,
 *          two triangles per cell, additive blending of 1/4 grey: with the
 *          rasterization rules every covered pixel is lit exactly once, so
 *          the mesh is a flat 64 and any crack (0) or overlap (128) shows.
 * Nothing depends on the clock, so every run draws the same frames. */
#include <EGL/egl.h>
#include <GLES2/gl2.h>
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

constexpr int MAXV = 96 * 72 * 6 * 7; /* floats: 7 per vertex */
static GLfloat verts[MAXV];

int main(int argc, char** argv) {
    scene::program_name = "raster_stress";
    const int width = argc > 2 ? atoi(argv[1]) : 160, height = argc > 2 ? atoi(argv[2]) : 120;
    const scene::Window window = scene::egl_window(width, height, false, 2, 0, 16);
    EGLDisplay ed = window.display;
    EGLSurface surf = window.surface;

    /* Positions arrive in clip space (x, y, z, w); a colour per vertex. */
    const char* vs =
        "attribute vec4 clip;\n"
        "attribute vec3 rgb;\n"
        "varying vec3 color;\n"
        "void main() { color = rgb; gl_Position = clip; }\n";
    const char* fs =
        "precision mediump float;\n"
        "varying vec3 color;\n"
        "void main() { gl_FragColor = vec4(color, 1.0); }\n";
    GLuint prog = glCreateProgram();
    glAttachShader(prog, shader(GL_VERTEX_SHADER, vs));
    glAttachShader(prog, shader(GL_FRAGMENT_SHADER, fs));
    glBindAttribLocation(prog, 0, "clip");
    glBindAttribLocation(prog, 1, "rgb");
    glLinkProgram(prog);
    GLint linked = 0;
    glGetProgramiv(prog, GL_LINK_STATUS, &linked);
    if (!linked) die("program did not link");
    glUseProgram(prog);
    GLuint vbo;
    glGenBuffers(1, &vbo);
    glBindBuffer(GL_ARRAY_BUFFER, vbo);
    glEnableVertexAttribArray(0);
    glEnableVertexAttribArray(1);
    glViewport(0, 0, width, height);

    for (int f = 0; f < 5; ++f) {
        glClearColor(f == 0 ? 0.2f : 0.0f, f == 0 ? 0.2f : 0.0f, f == 0 ? 0.2f : 0.0f, 1.0f);
        glClear(GL_COLOR_BUFFER_BIT);
        glDisable(GL_BLEND);
        int count = 0; /* vertices, 7 floats each */
        GLfloat* v = verts;
#define VTX(X, Y, Z, W, R, G, B) \
    do {                         \
        *v++ = (X);              \
        *v++ = (Y);              \
        *v++ = (Z);              \
        *v++ = (W);              \
        *v++ = (R);              \
        *v++ = (G);              \
        *v++ = (B);              \
        ++count;                 \
    } while (0)
        if (f == 1) {
            /* Eye space: x right, y up, looking down -z; near 0.1, far 50.
             * Each triangle has one vertex behind the eye (z = +2) and two
             * ahead; the clip-space w of the one behind is negative. */
            const float nn = 0.1f, fa = 50.0f, t = 1.0f / tanf(0.5f),
                        a = (float)width / (float)height;
            for (int k = 0; k < 12; ++k) {
                const float ang0 = 6.2831853f * (float)k / 12.0f,
                            ang1 = 6.2831853f * (float)(k + 1) / 12.0f;
                const float ex[3] = {0.3f * cosf(ang0), 3.0f * cosf(ang0), 3.0f * cosf(ang1)};
                const float ey[3] = {0.3f * sinf(ang0), 3.0f * sinf(ang0), 3.0f * sinf(ang1)};
                const float ez[3] = {2.0f, -4.0f - (float)(k % 3), -4.0f - (float)((k + 1) % 3)};
                for (int i = 0; i < 3; ++i) {
                    const float cx = t / a * ex[i], cy = t * ey[i];
                    const float cz = (fa + nn) / (nn - fa) * ez[i] + 2 * fa * nn / (nn - fa),
                                cw = -ez[i];
                    VTX(cx, cy, cz, cw, hash((unsigned)k * 3u + 1u),
                        0.3f + 0.7f * hash((unsigned)k + 99u), (float)i / 2.0f);
                }
            }
        } else if (f == 2) {
            /* Wedges from the window's centre to two points far outside. */
            const float far_[4] = {1e3f, 1e4f, 1e5f, 1e6f};
            for (int k = 0; k < 8; ++k) {
                const float r = far_[k % 4], a0 = 6.2831853f * (float)k / 8.0f + 0.1f,
                            a1 = a0 + 6.2831853f / 8.0f;
                VTX(0.05f * (float)(k % 3), 0.04f * (float)(k % 2), 0.0f, 1.0f, 1.0f, 0.2f, 0.2f);
                VTX(r * cosf(a0), r * sinf(a0), 0.0f, 1.0f, 0.2f, 1.0f, 0.2f);
                VTX(r * cosf(a1), r * sinf(a1), 0.0f, 1.0f, 0.2f, 0.2f, 1.0f);
            }
        } else if (f == 3) {
            /* 600 slivers around (0.1, -0.05), each 0.05 of a pixel wide at
             * the far end, reaching past the window. */
            glEnable(GL_BLEND);
            glBlendFunc(GL_ONE, GL_ONE);
            const int m = 600;
            for (int k = 0; k < m; ++k) {
                const float a0 = 6.2831853f * (float)k / (float)m,
                            a1 = 6.2831853f * (float)(k + 1) / (float)m;
                const float r = 1.5f;
                VTX(0.1f, -0.05f, 0.0f, 1.0f, 0.25f, 0.25f, 0.25f);
                VTX(0.1f + r * cosf(a0), -0.05f + r * sinf(a0), 0.0f, 1.0f, 0.25f, 0.25f, 0.25f);
                VTX(0.1f + r * cosf(a1), -0.05f + r * sinf(a1), 0.0f, 1.0f, 0.25f, 0.25f, 0.25f);
            }
        } else if (f == 4) {
            /* The jittered grid, covering most of the window. */
            glEnable(GL_BLEND);
            glBlendFunc(GL_ONE, GL_ONE);
            constexpr int GX = 96, GY = 72;
            static float px[GX + 1][GY + 1], py[GX + 1][GY + 1];
            for (int i = 0; i <= GX; ++i)
                for (int j = 0; j <= GY; ++j) {
                    const float jx =
                        (i == 0 || i == GX) ? 0.0f : (hash((unsigned)(i * 131 + j)) - 0.5f) * 0.6f;
                    const float jy = (j == 0 || j == GY)
                                         ? 0.0f
                                         : (hash((unsigned)(i * 7 + j * 977)) - 0.5f) * 0.6f;
                    px[i][j] = -0.9f + 1.8f * ((float)i + jx) / (float)GX;
                    py[i][j] = -0.9f + 1.8f * ((float)j + jy) / (float)GY;
                }
            for (int i = 0; i < GX; ++i)
                for (int j = 0; j < GY; ++j) {
                    VTX(px[i][j], py[i][j], 0.0f, 1.0f, 0.25f, 0.25f, 0.25f);
                    VTX(px[i + 1][j], py[i + 1][j], 0.0f, 1.0f, 0.25f, 0.25f, 0.25f);
                    VTX(px[i + 1][j + 1], py[i + 1][j + 1], 0.0f, 1.0f, 0.25f, 0.25f, 0.25f);
                    VTX(px[i][j], py[i][j], 0.0f, 1.0f, 0.25f, 0.25f, 0.25f);
                    VTX(px[i + 1][j + 1], py[i + 1][j + 1], 0.0f, 1.0f, 0.25f, 0.25f, 0.25f);
                    VTX(px[i][j + 1], py[i][j + 1], 0.0f, 1.0f, 0.25f, 0.25f, 0.25f);
                }
        }
#undef VTX
        if (count) {
            glBufferData(GL_ARRAY_BUFFER, (GLsizeiptr)(count * 7 * (int)sizeof(GLfloat)), verts,
                         GL_STREAM_DRAW);
            glVertexAttribPointer(0, 4, GL_FLOAT, GL_FALSE, 7 * sizeof(GLfloat), 0);
            glVertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, 7 * sizeof(GLfloat),
                                  (const void*)(4 * sizeof(GLfloat)));
            glDrawArrays(GL_TRIANGLES, 0, count);
        }
        eglSwapBuffers(ed, surf);
    }
    scene::close_window(window);
    return 0;
}
