/* Forward, deferred and forward+ shading with N point lights, for the
 * question "does deferred shading beat forward shading with many lights, and
 * what does its G-buffer cost?". OpenGL 3.3 core on an X11 window through
 * EGL (captured by traces/capture.sh under Xvfb; 3.3 so that softpipe
 * replays it too).
 *
 *   many_lights TECHNIQUE LIGHTS [FRAMES] [WIDTH HEIGHT]
 *   TECHNIQUE: forward | deferred | forwardplus;  LIGHTS: 1 .. 256
 *
 * The scene: a ground plane and a 4x4 grid of spheres, lit by LIGHTS point
 * lights (each with a radius of influence, smooth falloff to zero at it)
 * floating above them. The lights live in a 256x2 RGBA32F texture (position
 * and radius; colour) that every technique reads with texelFetch.
 *
 * forward      one pass; each pixel loops over every light.
 * deferred     a G-buffer pass into three RGBA16F targets (glDrawBuffers):
 *              position, normal and albedo with a specular weight; then a
 *              full-screen lighting pass that reads them and loops over every
 *              light.
 * forwardplus  a depth pre-pass; per-tile light lists for 16x16-pixel tiles
 *              (the lights whose sphere of influence overlaps the tile's
 *              screen rectangle, found here on the CPU from the same
 *              projection the GPU uses, and uploaded in an RGBA32F texture);
 *              then a shading pass with GL_LEQUAL that walks only its tile's
 *              list.
 *
 * Frame 0 is a plain grey clear (the first frame shown in a new X11 EGL
 * window replays blank; see traces/reference-notes.tsv); the lights drift a
 * fixed step each frame after it. */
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
using scene::shader;

static GLuint program(const char* vs, const char* fs) {
    return scene::program(vs, fs, {{0, "pos"}, {1, "nrm"}});
}

constexpr int MAXL = 256, TILE = 16, MAXT = 256;

/* Geometry pass vertex shader (all techniques). */
static const char* kVs =
    "#version 330 core\n"
    "in vec3 pos;\n"
    "in vec3 nrm;\n"
    "uniform mat4 mvp;\n"
    "out vec3 v_pos;\n"
    "out vec3 v_nrm;\n"
    "void main() { v_pos = pos; v_nrm = nrm; gl_Position = mvp * vec4(pos, 1.0); }\n";

/* The lighting function every technique uses. */
static const char* kLight =
    "uniform sampler2D lights;\n"
    "uniform vec3 eye;\n"
    "vec3 light(int i, vec3 p, vec3 n, vec3 albedo, float spec) {\n"
    "    vec4 lp = texelFetch(lights, ivec2(i, 0), 0);\n"
    "    vec3 lc = texelFetch(lights, ivec2(i, 1), 0).rgb;\n"
    "    vec3 d = lp.xyz - p;\n"
    "    float dist = length(d);\n"
    "    if (dist >= lp.w) return vec3(0.0);\n"
    "    vec3 l = d / dist;\n"
    "    float falloff = 1.0 - dist / lp.w;\n"
    "    falloff *= falloff;\n"
    "    vec3 h = normalize(l + normalize(eye - p));\n"
    "    float nl = max(dot(n, l), 0.0);\n"
    "    return lc * falloff * (albedo * nl + spec * pow(max(dot(n, h), 0.0), 24.0));\n"
    "}\n"
    "vec3 albedo_at(vec3 p) { return p.y < 0.01 ? vec3(0.55, 0.55, 0.5) : vec3(0.35, 0.5, 0.8); "
    "}\n";

static const char* kForwardFs =
    "#version 330 core\n"
    "%s"
    "uniform int count;\n"
    "in vec3 v_pos;\n"
    "in vec3 v_nrm;\n"
    "layout(location = 0) out vec4 out0;\n"
    "void main() {\n"
    "    vec3 n = normalize(v_nrm), a = albedo_at(v_pos), c = 0.04 * a;\n"
    "    for (int i = 0; i < count; ++i) c += light(i, v_pos, n, a, 0.4);\n"
    "    out0 = vec4(c / (c + 1.0), 1.0);\n"
    "}\n";

static const char* kGbufferFs =
    "#version 330 core\n"
    "in vec3 v_pos;\n"
    "in vec3 v_nrm;\n"
    "layout(location = 0) out vec4 out0;\n"
    "layout(location = 1) out vec4 out1;\n"
    "layout(location = 2) out vec4 out2;\n"
    "vec3 albedo_at(vec3 p) { return p.y < 0.01 ? vec3(0.55, 0.55, 0.5) : vec3(0.35, 0.5, 0.8); }\n"
    "void main() {\n"
    "    out0 = vec4(v_pos, 1.0);\n"
    "    out1 = vec4(normalize(v_nrm), 0.0);\n"
    "    out2 = vec4(albedo_at(v_pos), 0.4);\n"
    "}\n";

static const char* kFullscreenVs =
    "#version 330 core\n"
    "const vec2 corners[3] = vec2[3](vec2(-1.0, -1.0), vec2(3.0, -1.0), vec2(-1.0, 3.0));\n"
    "void main() { gl_Position = vec4(corners[gl_VertexID], 0.0, 1.0); }\n";

static const char* kDeferredFs =
    "#version 330 core\n"
    "%s"
    "uniform int count;\n"
    "uniform sampler2D g_pos;\n"
    "uniform sampler2D g_nrm;\n"
    "uniform sampler2D g_albedo;\n"
    "layout(location = 0) out vec4 out0;\n"
    "void main() {\n"
    "    ivec2 px = ivec2(gl_FragCoord.xy);\n"
    "    vec4 p = texelFetch(g_pos, px, 0);\n"
    "    if (p.w == 0.0) { out0 = vec4(0.05, 0.06, 0.09, 1.0); return; }\n"
    "    vec3 n = texelFetch(g_nrm, px, 0).xyz;\n"
    "    vec4 a = texelFetch(g_albedo, px, 0);\n"
    "    vec3 c = 0.04 * a.rgb;\n"
    "    for (int i = 0; i < count; ++i) c += light(i, p.xyz, n, a.rgb, a.w);\n"
    "    out0 = vec4(c / (c + 1.0), 1.0);\n"
    "}\n";

static const char* kDepthFs =
    "#version 330 core\n"
    "layout(location = 0) out vec4 out0;\n"
    "void main() { out0 = vec4(0.0); }\n";

static const char* kForwardPlusFs =
    "#version 330 core\n"
    "%s"
    "uniform sampler2D tiles;\n"
    "uniform int tiles_x;\n"
    "in vec3 v_pos;\n"
    "in vec3 v_nrm;\n"
    "layout(location = 0) out vec4 out0;\n"
    "void main() {\n"
    "    ivec2 t = ivec2(gl_FragCoord.xy) / 16;\n"
    "    int row = t.y * tiles_x + t.x;\n"
    "    int count = int(texelFetch(tiles, ivec2(0, row), 0).x);\n"
    "    vec3 n = normalize(v_nrm), a = albedo_at(v_pos), c = 0.04 * a;\n"
    "    for (int k = 0; k < count; ++k) {\n"
    "        int j = k + 1;\n"
    "        c += light(int(texelFetch(tiles, ivec2(j / 4, row), 0)[j % 4]), v_pos, n, a, 0.4);\n"
    "    }\n"
    "    out0 = vec4(c / (c + 1.0), 1.0);\n"
    "}\n";

/* Geometry: ground and 16 spheres, 6 floats a vertex. */
constexpr int SEG = 16, RINGS = 8, SPHERE = SEG * RINGS * 6;
static GLfloat verts[(6 + 16 * SPHERE) * 6];
static int nverts = 0;
static void vtx(float x, float y, float z, float nx, float ny, float nz) {
    GLfloat* v = &verts[nverts++ * 6];
    v[0] = x, v[1] = y, v[2] = z, v[3] = nx, v[4] = ny, v[5] = nz;
}
static void sphere(float cx, float cy, float cz, float r) {
    scene::sphere(vtx, cx, cy, cz, r, SEG, RINGS);
}

int main(int argc, char** argv) {
    scene::program_name = "many_lights";
    if (argc < 3) die("usage: many_lights TECHNIQUE LIGHTS [FRAMES] [WIDTH HEIGHT]");
    const int forward = !strcmp(argv[1], "forward"), deferred = !strcmp(argv[1], "deferred"),
              plus = !strcmp(argv[1], "forwardplus");
    if (!forward && !deferred && !plus) die("TECHNIQUE: forward, deferred or forwardplus");
    const int nl = atoi(argv[2]);
    if (nl < 1 || nl > MAXL) die("LIGHTS: 1 to 256");
    const int frames = argc > 3 ? atoi(argv[3]) : 4;
    const int width = argc > 5 ? atoi(argv[4]) : 160, height = argc > 5 ? atoi(argv[5]) : 120;

    const scene::Window window = scene::egl_window(width, height, true, 3, 3, 24);
    EGLDisplay ed = window.display;
    EGLSurface surf = window.surface;

    char fs[8192];
    GLuint geo, shade = 0, depth_only = 0;
    if (forward) {
        snprintf(fs, sizeof fs, kForwardFs, kLight);
        geo = program(kVs, fs);
    } else if (deferred) {
        geo = program(kVs, kGbufferFs);
        snprintf(fs, sizeof fs, kDeferredFs, kLight);
        shade = program(kFullscreenVs, fs);
    } else {
        depth_only = program(kVs, kDepthFs);
        snprintf(fs, sizeof fs, kForwardPlusFs, kLight);
        geo = program(kVs, fs);
    }

    /* The scene. */
    vtx(-8, 0, 8, 0, 1, 0), vtx(8, 0, 8, 0, 1, 0), vtx(8, 0, -8, 0, 1, 0);
    vtx(-8, 0, 8, 0, 1, 0), vtx(8, 0, -8, 0, 1, 0), vtx(-8, 0, -8, 0, 1, 0);
    for (int i = 0; i < 4; ++i)
        for (int j = 0; j < 4; ++j)
            sphere(-4.5f + 3.0f * (float)i, 0.8f, -4.5f + 3.0f * (float)j, 0.8f);
    const GLuint vao = scene::pos_nrm_vao(verts, nverts);

    /* Textures: lights (unit 0), tile lists (unit 4), G-buffer (1-3). */
    GLuint light_tex, tile_tex, gtex[3], gfbo = 0, gdepth;
    glGenTextures(1, &light_tex);
    glActiveTexture(GL_TEXTURE0);
    glBindTexture(GL_TEXTURE_2D, light_tex);
    glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA32F, MAXL, 2, 0, GL_RGBA, GL_FLOAT, NULL);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    const int tiles_x = (width + TILE - 1) / TILE, tiles_y = (height + TILE - 1) / TILE;
    constexpr int ROWW = (MAXL + 1 + 3) / 4;
    static GLfloat tile_data[MAXT * ROWW * 4];
    if (plus) {
        if (tiles_x * tiles_y > MAXT) die("too many tiles");
        glGenTextures(1, &tile_tex);
        glActiveTexture(GL_TEXTURE4);
        glBindTexture(GL_TEXTURE_2D, tile_tex);
        glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA32F, ROWW, tiles_x * tiles_y, 0, GL_RGBA, GL_FLOAT,
                     NULL);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    }
    if (deferred) {
        glGenTextures(3, gtex);
        for (int k = 0; k < 3; ++k) {
            glActiveTexture(GL_TEXTURE1 + k);
            glBindTexture(GL_TEXTURE_2D, gtex[k]);
            glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA16F, width, height, 0, GL_RGBA, GL_HALF_FLOAT,
                         NULL);
            glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
            glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
        }
        glGenRenderbuffers(1, &gdepth);
        glBindRenderbuffer(GL_RENDERBUFFER, gdepth);
        glRenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH_COMPONENT24, width, height);
        glGenFramebuffers(1, &gfbo);
        glBindFramebuffer(GL_FRAMEBUFFER, gfbo);
        for (int k = 0; k < 3; ++k)
            glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0 + k, GL_TEXTURE_2D, gtex[k],
                                   0);
        glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, gdepth);
        const GLenum bufs[3] = {GL_COLOR_ATTACHMENT0, GL_COLOR_ATTACHMENT1, GL_COLOR_ATTACHMENT2};
        glDrawBuffers(3, bufs);
        if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
            die("G-buffer incomplete");
        glBindFramebuffer(GL_FRAMEBUFFER, 0);
    }

    /* The eye at (0, 7, 11) looking down atan(7 / 11) at the origin. */
    const float ey = 7.0f, ez = 11.0f;
    float mvp[16];
    scene::look_down(mvp, 0.5f, (float)width / (float)height, 0.5f, 50.0f, ey, ez);

    glViewport(0, 0, width, height);
    glEnable(GL_DEPTH_TEST);
    glEnable(GL_CULL_FACE);
    static GLfloat light_data[MAXL * 2 * 4];
    for (int f = 0; f < frames; ++f) {
        if (f == 0) {
            glClearColor(0.2f, 0.2f, 0.2f, 1.0f);
            glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
            eglSwapBuffers(ed, surf);
            continue;
        }
        /* Lights in a disc over the scene, radius of influence shrinking as
         * their number grows, drifting round each frame. */
        const float radius = 2.0f + 10.0f / sqrtf((float)nl);
        for (int i = 0; i < nl; ++i) {
            const float a = 6.2831853f * hash((unsigned)i * 7u + 1u) + 0.15f * (float)f,
                        r = 7.0f * sqrtf(hash((unsigned)i * 13u + 5u));
            GLfloat* p = &light_data[i * 4];
            p[0] = r * cosf(a), p[1] = 0.6f + 1.2f * hash((unsigned)i * 3u + 2u),
            p[2] = r * sinf(a), p[3] = radius;
            GLfloat* col = &light_data[(MAXL + i) * 4];
            col[0] = 0.4f + 1.2f * hash((unsigned)i + 11u),
            col[1] = 0.4f + 1.2f * hash((unsigned)i + 23u);
            col[2] = 0.4f + 1.2f * hash((unsigned)i + 37u), col[3] = 1.0f;
        }
        glActiveTexture(GL_TEXTURE0);
        glBindTexture(GL_TEXTURE_2D, light_tex);
        glTexSubImage2D(GL_TEXTURE_2D, 0, 0, 0, MAXL, 2, GL_RGBA, GL_FLOAT, light_data);

        glBindVertexArray(vao);
        if (forward) {
            glClearColor(0.05f, 0.06f, 0.09f, 1.0f);
            glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
            glUseProgram(geo);
            glUniformMatrix4fv(glGetUniformLocation(geo, "mvp"), 1, GL_FALSE, mvp);
            glUniform3f(glGetUniformLocation(geo, "eye"), 0.0f, ey, ez);
            glUniform1i(glGetUniformLocation(geo, "lights"), 0);
            glUniform1i(glGetUniformLocation(geo, "count"), nl);
            glDrawArrays(GL_TRIANGLES, 0, nverts);
        } else if (deferred) {
            glBindFramebuffer(GL_FRAMEBUFFER, gfbo);
            glClearColor(0.0f, 0.0f, 0.0f, 0.0f);
            glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
            glUseProgram(geo);
            glUniformMatrix4fv(glGetUniformLocation(geo, "mvp"), 1, GL_FALSE, mvp);
            glDrawArrays(GL_TRIANGLES, 0, nverts);
            glBindFramebuffer(GL_FRAMEBUFFER, 0);
            glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
            glDisable(GL_DEPTH_TEST);
            glUseProgram(shade);
            glUniform3f(glGetUniformLocation(shade, "eye"), 0.0f, ey, ez);
            glUniform1i(glGetUniformLocation(shade, "lights"), 0);
            glUniform1i(glGetUniformLocation(shade, "g_pos"), 1);
            glUniform1i(glGetUniformLocation(shade, "g_nrm"), 2);
            glUniform1i(glGetUniformLocation(shade, "g_albedo"), 3);
            glUniform1i(glGetUniformLocation(shade, "count"), nl);
            glDrawArrays(GL_TRIANGLES, 0, 3);
            glEnable(GL_DEPTH_TEST);
        } else {
            /* Tile lists: project each light's bounding sphere to a screen
             * rectangle (conservatively, from the corners of its box). */
            memset(tile_data, 0, sizeof tile_data);
            for (int i = 0; i < nl; ++i) {
                const GLfloat* p = &light_data[i * 4];
                float x0 = 1e9f, y0 = 1e9f, x1 = -1e9f, y1 = -1e9f;
                int behind = 0;
                for (int k = 0; k < 8; ++k) {
                    const float q[4] = {p[0] + ((k & 1) ? p[3] : -p[3]),
                                        p[1] + ((k & 2) ? p[3] : -p[3]),
                                        p[2] + ((k & 4) ? p[3] : -p[3]), 1.0f};
                    float cl[4];
                    for (int row = 0; row < 4; ++row)
                        cl[row] = mvp[row] * q[0] + mvp[4 + row] * q[1] + mvp[8 + row] * q[2] +
                                  mvp[12 + row] * q[3];
                    if (cl[3] <= 0.01f) {
                        behind = 1;
                        break;
                    }
                    const float sx = (cl[0] / cl[3] * 0.5f + 0.5f) * (float)width,
                                sy = (cl[1] / cl[3] * 0.5f + 0.5f) * (float)height;
                    x0 = fminf(x0, sx), x1 = fmaxf(x1, sx), y0 = fminf(y0, sy), y1 = fmaxf(y1, sy);
                }
                if (behind) x0 = y0 = -1e9f, x1 = y1 = 1e9f;
                for (int ty = 0; ty < tiles_y; ++ty)
                    for (int tx = 0; tx < tiles_x; ++tx) {
                        if (x1 < (float)(tx * TILE) || x0 > (float)((tx + 1) * TILE) ||
                            y1 < (float)(ty * TILE) || y0 > (float)((ty + 1) * TILE))
                            continue;
                        GLfloat* row = &tile_data[(ty * tiles_x + tx) * ROWW * 4];
                        const int cnt = (int)row[0];
                        row[1 + cnt] = (GLfloat)i;
                        row[0] = (GLfloat)(cnt + 1);
                    }
            }
            glActiveTexture(GL_TEXTURE4);
            glBindTexture(GL_TEXTURE_2D, tile_tex);
            glTexSubImage2D(GL_TEXTURE_2D, 0, 0, 0, ROWW, tiles_x * tiles_y, GL_RGBA, GL_FLOAT,
                            tile_data);
            glClearColor(0.05f, 0.06f, 0.09f, 1.0f);
            glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
            glUseProgram(depth_only);
            glUniformMatrix4fv(glGetUniformLocation(depth_only, "mvp"), 1, GL_FALSE, mvp);
            glColorMask(GL_FALSE, GL_FALSE, GL_FALSE, GL_FALSE);
            glDrawArrays(GL_TRIANGLES, 0, nverts);
            glColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
            glDepthFunc(GL_LEQUAL);
            glDepthMask(GL_FALSE);
            glUseProgram(geo);
            glUniformMatrix4fv(glGetUniformLocation(geo, "mvp"), 1, GL_FALSE, mvp);
            glUniform3f(glGetUniformLocation(geo, "eye"), 0.0f, ey, ez);
            glUniform1i(glGetUniformLocation(geo, "lights"), 0);
            glUniform1i(glGetUniformLocation(geo, "tiles"), 4);
            glUniform1i(glGetUniformLocation(geo, "tiles_x"), tiles_x);
            glDrawArrays(GL_TRIANGLES, 0, nverts);
            glDepthMask(GL_TRUE);
            glDepthFunc(GL_LESS);
        }
        eglSwapBuffers(ed, surf);
    }
    scene::close_window(window);
    return 0;
}
