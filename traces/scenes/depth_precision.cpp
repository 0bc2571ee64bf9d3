/* Depth precision: where a depth buffer fails (z-fighting) and what fixes
 * it. OpenGL 4.5 core on an X11 window through EGL (captured by
 * traces/capture.sh under Xvfb).
 *
 *   depth_precision MODE [FRAMES] [WIDTH HEIGHT]
 *
 * Four pairs of walls face the eye at 50, 200, 800 and 3200 units (each
 * sized to fill a quarter of the window): in each pair a red wall is drawn
 * first and a green one 0.1 units nearer second; near is 0.1 and far 5000.
 * The green wall wins a pixel only if its depth is strictly nearer, so
 * every red pixel in a frame is one where the depth buffer could not tell
 * the walls apart (a depth tie at its precision, or worse). With the
 * standard mapping and 24 bits a depth step is about 0.6 (d / 1000)^2 units
 * at distance d, so the pairs at 800 and 3200 fight.
 *
 * MODE:
 *   standard      GL's default mapping of clip z in [-w, w] to [0, 1], a
 *                 24-bit depth buffer, GL_LESS: fights from a few hundred
 *                 units on.
 *   standard32f   the same mapping with a DEPTH32F buffer: hardly better,
 *                 as floats are densest near 0 and this mapping crowds the
 *                 far distances near 1.
 *   reverse       reverse Z: glClipControl(GL_LOWER_LEFT, GL_ZERO_TO_ONE), a
 *                 projection that maps near to 1 and far to 0, a DEPTH32F
 *                 buffer cleared to 0, GL_GREATER.
 *   far-absolute  reverse Z, with the scene and the eye 3e6 units from the
 *                 origin and the world positions in the vertex buffer as
 *                 floats (their spacing there is 0.25 units): each pair of
 *                 walls collapses into one plane.
 *   far-relative  the same scene with camera-relative positions: the
 *                 program subtracts the eye's position in double precision
 *                 before it makes floats, and the view has no translation.
 *   attachment-swap  every pair of walls 1460 units away and 0.01 apart,
 *                 turned about the vertical so that depth varies across them,
 *                 near 0.05 and far 1e5, the standard mapping: frame 1 into
 *                 a DEPTH32F texture attachment, later frames into a
 *                 DEPTH_COMPONENT24 renderbuffer attached in its place on
 *                 the same framebuffer object (glFramebufferRenderbuffer
 *                 replaces the texture): the walls fight in both, each with
 *                 its own format's rounding.
 *
 * The scene is drawn into a framebuffer object (an RGBA8 colour texture and
 * the mode's depth renderbuffer), then copied to the window with texelFetch.
 * Frame 0 is a plain grey clear (the first frame shown in a new X11 EGL
 * window replays blank; see traces/reference-notes.tsv); the eye moves
 * forward a fixed step each frame after it. */
#define GL_GLEXT_PROTOTYPES 1
#include <EGL/egl.h>
#include <EGL/eglext.h>
#include <GL/glcorearb.h>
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

static GLuint program(const char* vs, const char* fs) {
    GLuint p = glCreateProgram();
    glAttachShader(p, shader(GL_VERTEX_SHADER, vs));
    glAttachShader(p, shader(GL_FRAGMENT_SHADER, fs));
    glLinkProgram(p);
    GLint ok = 0;
    glGetProgramiv(p, GL_LINK_STATUS, &ok);
    if (!ok) die("program did not link");
    return p;
}

constexpr int GRID = 4, WALLS = 4, WALL_VERTS = GRID * GRID * 6, PLANE_VERTS = WALLS * WALL_VERTS;
static GLfloat verts[2 * PLANE_VERTS * 3];

int main(int argc, char** argv) {
    scene::program_name = "depth_precision";
    if (argc < 2) die("usage: depth_precision MODE [FRAMES] [WIDTH HEIGHT]");
    const char* mode = argv[1];
    const int frames = argc > 2 ? atoi(argv[2]) : 4;
    const int width = argc > 4 ? atoi(argv[3]) : 160, height = argc > 4 ? atoi(argv[4]) : 120;
    const int standard = !strcmp(mode, "standard"), standard32f = !strcmp(mode, "standard32f");
    const int reverse = !strcmp(mode, "reverse"), far_abs = !strcmp(mode, "far-absolute"),
              far_rel = !strcmp(mode, "far-relative"), swap = !strcmp(mode, "attachment-swap");
    if (!standard && !standard32f && !reverse && !far_abs && !far_rel && !swap)
        die("MODE: standard, standard32f, reverse, far-absolute, far-relative or attachment-swap");
    const int reversed = reverse || far_abs || far_rel;
    const double origin = (far_abs || far_rel) ? 3.0e6 : 0.0;

    const scene::Window window = scene::egl_window(width, height, true, 4, 5, 0);
    EGLDisplay ed = window.display;
    EGLSurface surf = window.surface;

    const GLuint scene = program(
        "#version 450 core\n"
        "layout(location = 0) in vec3 pos;\n"
        "uniform mat4 mvp;\n"
        "void main() { gl_Position = mvp * vec4(pos, 1.0); }\n",
        "#version 450 core\n"
        "uniform vec4 color;\n"
        "out vec4 o;\n"
        "void main() { o = color; }\n");
    const GLuint copy = program(
        "#version 450 core\n"
        "const vec2 corners[3] = vec2[3](vec2(-1.0, -1.0), vec2(3.0, -1.0), vec2(-1.0, 3.0));\n"
        "void main() { gl_Position = vec4(corners[gl_VertexID], 0.0, 1.0); }\n",
        "#version 450 core\n"
        "uniform sampler2D image;\n"
        "out vec4 o;\n"
        "void main() { o = texelFetch(image, ivec2(gl_FragCoord.xy), 0); }\n");

    /* The framebuffer object. */
    GLuint fbo, color, depth;
    glGenTextures(1, &color);
    glBindTexture(GL_TEXTURE_2D, color);
    glTexStorage2D(GL_TEXTURE_2D, 1, GL_RGBA8, width, height);
    glGenRenderbuffers(1, &depth);
    glBindRenderbuffer(GL_RENDERBUFFER, depth);
    glRenderbufferStorage(GL_RENDERBUFFER, standard ? GL_DEPTH_COMPONENT24 : GL_DEPTH_COMPONENT32F,
                          width, height);
    glGenFramebuffers(1, &fbo);
    glBindFramebuffer(GL_FRAMEBUFFER, fbo);
    glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, color, 0);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, depth);
    GLuint depth24 = 0, depth32f_tex = 0;
    if (swap) {
        /* First a DEPTH32F texture; the DEPTH24 renderbuffer replaces it at frame 2. */
        glRenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH_COMPONENT24, width, height);
        depth24 = depth;
        glGenTextures(1, &depth32f_tex);
        glBindTexture(GL_TEXTURE_2D, depth32f_tex);
        glTexStorage2D(GL_TEXTURE_2D, 1, GL_DEPTH_COMPONENT32F, width, height);
        glFramebufferTexture2D(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_TEXTURE_2D, depth32f_tex, 0);
    }
    if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
        die("framebuffer incomplete");

    GLuint vao, vbo;
    glGenVertexArrays(1, &vao);
    glBindVertexArray(vao);
    glGenBuffers(1, &vbo);
    glBindBuffer(GL_ARRAY_BUFFER, vbo);
    glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 0, 0);
    glEnableVertexAttribArray(0);
    if (reversed) glClipControl(GL_LOWER_LEFT, GL_ZERO_TO_ONE);

    const float nn = swap ? 0.05f : 0.1f, fa = swap ? 1.0e5f : 5000.0f,
                t = 1.0f / tanf(0.5f * 0.9f), aspect = (float)width / (float)height;
    const GLint mvp_loc = glGetUniformLocation(scene, "mvp"),
                color_loc = glGetUniformLocation(scene, "color");
    const GLint image_loc = glGetUniformLocation(copy, "image");
    for (int f = 0; f < frames; ++f) {
        if (f == 0) {
            glBindFramebuffer(GL_FRAMEBUFFER, 0);
            glViewport(0, 0, width, height);
            glClearColor(0.2f, 0.2f, 0.2f, 1.0f);
            glClear(GL_COLOR_BUFFER_BIT);
            eglSwapBuffers(ed, surf);
            continue;
        }
        /* The eye, in double precision. */
        const double ex = origin + 0.37, ey = 2.0, ez = origin - 3.0 * (double)f;
        /* The walls' vertices: absolute floats, or relative to the eye. All
         * red walls first, then all green ones. */
        GLfloat* v = verts;
        static const double spread[WALLS] = {50.0, 200.0, 800.0, 3200.0},
                            same[WALLS] = {1460.0, 1460.0, 1460.0, 1460.0};
        const double* dist = swap ? same : spread;
        const double gap = swap ? 0.01 : 0.1;
        static const double sx[WALLS] = {-0.3, 0.3, -0.3, 0.3}, sy[WALLS] = {0.2, 0.2, -0.2, -0.2};
        for (int plane = 0; plane < 2; ++plane)
            for (int w = 0; w < WALLS; ++w) {
                const double d = dist[w] + (plane ? 0.0 : gap), half = 0.13 * dist[w];
                const double cx = ex + sx[w] * dist[w], cy = ey + sy[w] * dist[w], cz = ez - d;
                for (int i = 0; i < GRID; ++i)
                    for (int k = 0; k < GRID; ++k) {
                        const double x0 = cx - half + 2 * half * i / GRID,
                                     x1 = cx - half + 2 * half * (i + 1) / GRID;
                        const double y0 = cy - half + 2 * half * k / GRID,
                                     y1 = cy - half + 2 * half * (k + 1) / GRID;
                        const double q[6][2] = {{x0, y0}, {x1, y0}, {x1, y1},
                                                {x0, y0}, {x1, y1}, {x0, y1}};
                        for (int c = 0; c < 6; ++c) {
                            *v++ = far_rel ? (GLfloat)(q[c][0] - ex) : (GLfloat)q[c][0];
                            *v++ = far_rel ? (GLfloat)(q[c][1] - ey) : (GLfloat)q[c][1];
                            /* attachment-swap: walls turned about y, so depth varies across them.
                             */
                            const double z = swap ? cz + 0.4 * (q[c][0] - cx) : cz;
                            *v++ = far_rel ? (GLfloat)(z - ez) : (GLfloat)z;
                        }
                    }
            }
        glBufferData(GL_ARRAY_BUFFER, sizeof verts, verts, GL_STREAM_DRAW);
        /* Projection (column-major), looking down -z with a slight pitch. */
        float p[16] = {0};
        p[0] = t / aspect;
        p[5] = t;
        p[11] = -1.0f;
        if (reversed) {
            /* Clip z = w at near (depth 1) and 0 at far (depth 0). */
            p[10] = nn / (fa - nn);
            p[14] = fa * nn / (fa - nn);
        } else {
            p[10] = (fa + nn) / (nn - fa);
            p[14] = 2.0f * fa * nn / (nn - fa);
        }
        const float pitch = 0.0f, cp = cosf(pitch), sp = sinf(pitch);
        /* view = rotate_x(pitch) * translate(-eye); the translation is in
         * float (absolute) or absent (camera-relative positions). */
        const float tx = far_rel ? 0.0f : (float)-ex, ty = far_rel ? 0.0f : (float)-ey,
                    tz = far_rel ? 0.0f : (float)-ez;
        const float view[16] = {
            1, 0, 0, 0, 0, cp, -sp, 0, 0, sp, cp, 0, tx, cp * ty + sp * tz, -sp * ty + cp * tz, 1};
        float m[16];
        for (int col = 0; col < 4; ++col)
            for (int row = 0; row < 4; ++row) {
                float acc = 0;
                for (int k = 0; k < 4; ++k) acc += p[k * 4 + row] * view[col * 4 + k];
                m[col * 4 + row] = acc;
            }

        glBindFramebuffer(GL_FRAMEBUFFER, fbo);
        if (swap && f == 2) {
            glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER,
                                      depth24);
            if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
                die("framebuffer incomplete after the attachment swap");
        }
        glViewport(0, 0, width, height);
        glEnable(GL_DEPTH_TEST);
        glDepthFunc(reversed ? GL_GREATER : GL_LESS);
        glClearDepth(reversed ? 0.0 : 1.0);
        glClearColor(0.35f, 0.5f, 0.7f, 1.0f);
        glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
        glUseProgram(scene);
        glUniformMatrix4fv(mvp_loc, 1, GL_FALSE, m);
        glBindVertexArray(vao);
        glUniform4f(color_loc, 0.85f, 0.1f, 0.1f, 1.0f);
        glDrawArrays(GL_TRIANGLES, 0, PLANE_VERTS);
        glUniform4f(color_loc, 0.1f, 0.75f, 0.2f, 1.0f);
        glDrawArrays(GL_TRIANGLES, PLANE_VERTS, PLANE_VERTS);

        glBindFramebuffer(GL_FRAMEBUFFER, 0);
        glDisable(GL_DEPTH_TEST);
        glUseProgram(copy);
        glActiveTexture(GL_TEXTURE0);
        glBindTexture(GL_TEXTURE_2D, color);
        glUniform1i(image_loc, 0);
        glDrawArrays(GL_TRIANGLES, 0, 3);
        eglSwapBuffers(ed, surf);
    }
    scene::close_window(window);
    return 0;
}
