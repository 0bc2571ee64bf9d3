/* Shadow maps: where they acne and alias, and what bias and filtering do.
 * OpenGL 3.3 core on an X11 window through EGL (captured by
 * traces/capture.sh under Xvfb; 3.3 so that softpipe replays it too).
 *
 *   shadow_maps MODE [FRAMES] [WIDTH HEIGHT]
 *
 * A ground plane with three boxes under a directional light, low in the
 * sky. Pass 1 renders the light's view into a 256x256 DEPTH_COMPONENT24
 * texture (a depth-only framebuffer object, glDrawBuffer(GL_NONE)); pass 2
 * shades the scene, comparing each pixel's depth in light space with the map
 * through a sampler2DShadow (GL_COMPARE_REF_TO_TEXTURE, bilinear: each
 * compare lookup filters four comparisons).
 *
 * MODE:
 *   nobias   hard shadows, no bias: the lit ground shadows itself (acne)
 *   bias     hard shadows, slope-scaled bias in pass 1
 *            (glPolygonOffset(2.0, 4.0)): acne gone
 *   pcf3     bias and a 3x3 percentage-closer filter
 *   poisson  bias and 16 Poisson-disk taps over a 2.5-texel radius
 *   pcss     bias and a PCSS-style search: 16 raw depths (a second sampler
 *            object on the same texture, without comparison) give the mean
 *            blocker depth, the penumbra grows with the receiver's distance
 *            from it, and 16 Poisson taps filter over that width
 *
 * Frame 0 is a plain grey clear (the first frame shown in a new X11 EGL
 * window replays blank; see traces/reference-notes.tsv); the light turns a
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
using scene::mul;
using scene::shader;

static GLuint program(const char* vs, const char* fs) {
    return scene::program(vs, fs, {{0, "pos"}, {1, "nrm"}});
}

/* A view from `eye` towards `at`, y up (column-major). */
static void look_at(float* m, const float* eye, const float* at) {
    float f[3] = {at[0] - eye[0], at[1] - eye[1], at[2] - eye[2]};
    float l = sqrtf(f[0] * f[0] + f[1] * f[1] + f[2] * f[2]);
    for (int i = 0; i < 3; ++i) f[i] /= l;
    float s[3] = {-f[2], 0, f[0]};
    l = sqrtf(s[0] * s[0] + s[2] * s[2]);
    s[0] /= l;
    s[2] /= l;
    const float u[3] = {s[1] * f[2] - s[2] * f[1], s[2] * f[0] - s[0] * f[2],
                        s[0] * f[1] - s[1] * f[0]};
    const float v[16] = {s[0],
                         u[0],
                         -f[0],
                         0,
                         s[1],
                         u[1],
                         -f[1],
                         0,
                         s[2],
                         u[2],
                         -f[2],
                         0,
                         -(s[0] * eye[0] + s[1] * eye[1] + s[2] * eye[2]),
                         -(u[0] * eye[0] + u[1] * eye[1] + u[2] * eye[2]),
                         (f[0] * eye[0] + f[1] * eye[1] + f[2] * eye[2]),
                         1};
    memcpy(m, v, sizeof v);
}

static const char* kDepthVs =
    "#version 330 core\n"
    "in vec3 pos;\n"
    "uniform mat4 light_mvp;\n"
    "void main() { gl_Position = light_mvp * vec4(pos, 1.0); }\n";
static const char* kDepthFs =
    "#version 330 core\n"
    "void main() {}\n";

static const char* kVs =
    "#version 330 core\n"
    "in vec3 pos;\n"
    "in vec3 nrm;\n"
    "uniform mat4 mvp;\n"
    "uniform mat4 light_mvp;\n"
    "out vec3 v_normal;\n"
    "out vec4 v_light;\n"
    "void main() {\n"
    "    v_normal = nrm;\n"
    "    v_light = light_mvp * vec4(pos, 1.0);\n"
    "    gl_Position = mvp * vec4(pos, 1.0);\n"
    "}\n";

/* The shading pass: MODE_* picks the filter. */
static const char* kFsHead =
    "#version 330 core\n"
    "uniform sampler2DShadow shadow_map;\n"
    "uniform sampler2D depth_map;\n"
    "uniform vec3 light_dir;\n"
    "in vec3 v_normal;\n"
    "in vec4 v_light;\n"
    "out vec4 color;\n"
    "const vec2 poisson[16] = vec2[16](vec2(-0.942, -0.399), vec2(0.946, -0.769), vec2(-0.094, "
    "-0.929),\n"
    "    vec2(0.345, 0.294), vec2(-0.916, 0.458), vec2(-0.815, -0.879), vec2(-0.383, 0.277), "
    "vec2(0.975, 0.756),\n"
    "    vec2(0.443, -0.975), vec2(0.537, -0.474), vec2(-0.265, -0.419), vec2(0.792, 0.191), "
    "vec2(-0.242, 0.997),\n"
    "    vec2(-0.814, 0.914), vec2(0.200, 0.786), vec2(0.144, -0.141));\n"
    "const float texel = 1.0 / 256.0;\n"
    "float lit() {\n"
    "    vec3 p = v_light.xyz / v_light.w * 0.5 + 0.5;\n"
    "    if (p.x < 0.0 || p.x > 1.0 || p.y < 0.0 || p.y > 1.0) return 1.0;\n";
static const char* kHard = "    return texture(shadow_map, p);\n}\n";
static const char* kPcf3 =
    "    float sum = 0.0;\n"
    "    for (int y = -1; y <= 1; ++y)\n"
    "        for (int x = -1; x <= 1; ++x) sum += texture(shadow_map, vec3(p.xy + vec2(x, y) * "
    "texel, p.z));\n"
    "    return sum / 9.0;\n}\n";
static const char* kPoisson =
    "    float sum = 0.0;\n"
    "    for (int i = 0; i < 16; ++i) sum += texture(shadow_map, vec3(p.xy + poisson[i] * 2.5 * "
    "texel, p.z));\n"
    "    return sum / 16.0;\n}\n";
static const char* kPcss =
    "    float blockers = 0.0, depth = 0.0;\n"
    "    for (int i = 0; i < 16; ++i) {\n"
    "        float d = texture(depth_map, p.xy + poisson[i] * 6.0 * texel).r;\n"
    "        if (d < p.z - 0.002) { blockers += 1.0; depth += d; }\n"
    "    }\n"
    "    if (blockers == 0.0) return 1.0;\n"
    "    depth /= blockers;\n"
    "    float radius = clamp((p.z - depth) / depth * 40.0, 1.0, 8.0);\n"
    "    float sum = 0.0;\n"
    "    for (int i = 0; i < 16; ++i) sum += texture(shadow_map, vec3(p.xy + poisson[i] * radius * "
    "texel, p.z));\n"
    "    return sum / 16.0;\n}\n";
static const char* kFsTail =
    "void main() {\n"
    "    vec3 n = normalize(v_normal);\n"
    "    float diffuse = max(dot(n, -light_dir), 0.0);\n"
    "    vec3 albedo = n.y > 0.9 ? vec3(0.75, 0.72, 0.65) : vec3(0.3, 0.45, 0.8);\n"
    "    color = vec4(albedo * (0.2 + 0.8 * diffuse * lit()), 1.0);\n"
    "}\n";

/* Ground and three boxes: 6 floats a vertex (position, normal). */
static GLfloat verts[(6 + 3 * 36) * 6];
static int nverts = 0;
static void vtx(float x, float y, float z, float nx, float ny, float nz) {
    GLfloat* v = &verts[nverts++ * 6];
    v[0] = x, v[1] = y, v[2] = z, v[3] = nx, v[4] = ny, v[5] = nz;
}
static void quad(const float* a, const float* b, const float* c, const float* d, const float* n) {
    vtx(a[0], a[1], a[2], n[0], n[1], n[2]);
    vtx(b[0], b[1], b[2], n[0], n[1], n[2]);
    vtx(c[0], c[1], c[2], n[0], n[1], n[2]);
    vtx(a[0], a[1], a[2], n[0], n[1], n[2]);
    vtx(c[0], c[1], c[2], n[0], n[1], n[2]);
    vtx(d[0], d[1], d[2], n[0], n[1], n[2]);
}
static void box(float cx, float cz, float hx, float hy, float hz) {
    const float x0 = cx - hx, x1 = cx + hx, y0 = 0, y1 = 2 * hy, z0 = cz - hz, z1 = cz + hz;
    const float p[8][3] = {{x0, y0, z0}, {x1, y0, z0}, {x1, y1, z0}, {x0, y1, z0},
                           {x0, y0, z1}, {x1, y0, z1}, {x1, y1, z1}, {x0, y1, z1}};
    const float nx[3] = {1, 0, 0}, mx[3] = {-1, 0, 0}, ny[3] = {0, 1, 0}, my[3] = {0, -1, 0},
                nz[3] = {0, 0, 1}, mz[3] = {0, 0, -1};
    quad(p[4], p[5], p[6], p[7], nz);
    quad(p[1], p[0], p[3], p[2], mz);
    quad(p[5], p[1], p[2], p[6], nx);
    quad(p[0], p[4], p[7], p[3], mx);
    quad(p[7], p[6], p[2], p[3], ny);
    quad(p[0], p[1], p[5], p[4], my);
}

int main(int argc, char** argv) {
    scene::program_name = "shadow_maps";
    if (argc < 2) die("usage: shadow_maps MODE [FRAMES] [WIDTH HEIGHT]");
    const char* mode = argv[1];
    const char* filter = NULL;
    int bias = 1;
    if (!strcmp(mode, "nobias"))
        filter = kHard, bias = 0;
    else if (!strcmp(mode, "bias"))
        filter = kHard;
    else if (!strcmp(mode, "pcf3"))
        filter = kPcf3;
    else if (!strcmp(mode, "poisson"))
        filter = kPoisson;
    else if (!strcmp(mode, "pcss"))
        filter = kPcss;
    else
        die("MODE: nobias, bias, pcf3, poisson or pcss");
    const int frames = argc > 2 ? atoi(argv[2]) : 4;
    const int width = argc > 4 ? atoi(argv[3]) : 160, height = argc > 4 ? atoi(argv[4]) : 120;

    const scene::Window window = scene::egl_window(width, height, true, 3, 3, 24);
    EGLDisplay ed = window.display;
    EGLSurface surf = window.surface;

    const GLuint depth_prog = program(kDepthVs, kDepthFs);
    char fs[8192];
    snprintf(fs, sizeof fs, "%s%s%s", kFsHead, filter, kFsTail);
    const GLuint prog = program(kVs, fs);

    /* The scene. */
    const float g = 12.0f, up[3] = {0, 1, 0};
    const float ga[3] = {-g, 0, g}, gb[3] = {g, 0, g}, gc[3] = {g, 0, -g}, gd[3] = {-g, 0, -g};
    quad(ga, gb, gc, gd, up);
    box(-2.0f, 0.0f, 1.0f, 1.0f, 1.0f);
    box(2.5f, -1.5f, 0.7f, 1.8f, 0.7f);
    box(0.5f, 2.5f, 1.4f, 0.4f, 0.9f);
    const GLuint vao = scene::pos_nrm_vao(verts, nverts);

    /* The shadow map: a depth texture in a depth-only framebuffer object,
     * and two sampler objects on it (comparison, and raw depth for PCSS). */
    constexpr int S = 256;
    GLuint map, fbo, samplers[2];
    glGenTextures(1, &map);
    glActiveTexture(GL_TEXTURE0);
    glBindTexture(GL_TEXTURE_2D, map);
    glTexImage2D(GL_TEXTURE_2D, 0, GL_DEPTH_COMPONENT24, S, S, 0, GL_DEPTH_COMPONENT,
                 GL_UNSIGNED_INT, NULL);
    glActiveTexture(GL_TEXTURE1);
    glBindTexture(GL_TEXTURE_2D, map);
    glGenSamplers(2, samplers);
    for (int k = 0; k < 2; ++k) {
        glSamplerParameteri(samplers[k], GL_TEXTURE_MIN_FILTER, k == 0 ? GL_LINEAR : GL_NEAREST);
        glSamplerParameteri(samplers[k], GL_TEXTURE_MAG_FILTER, k == 0 ? GL_LINEAR : GL_NEAREST);
        glSamplerParameteri(samplers[k], GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
        glSamplerParameteri(samplers[k], GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
    }
    glSamplerParameteri(samplers[0], GL_TEXTURE_COMPARE_MODE, GL_COMPARE_REF_TO_TEXTURE);
    glSamplerParameteri(samplers[0], GL_TEXTURE_COMPARE_FUNC, GL_LEQUAL);
    glBindSampler(0, samplers[0]);
    glBindSampler(1, samplers[1]);
    glGenFramebuffers(1, &fbo);
    glBindFramebuffer(GL_FRAMEBUFFER, fbo);
    glFramebufferTexture2D(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_TEXTURE_2D, map, 0);
    glDrawBuffer(GL_NONE);
    glReadBuffer(GL_NONE);
    if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
        die("framebuffer incomplete");
    glBindFramebuffer(GL_FRAMEBUFFER, 0);

    glUseProgram(prog);
    glUniform1i(glGetUniformLocation(prog, "shadow_map"), 0);
    glUniform1i(glGetUniformLocation(prog, "depth_map"), 1);
    const float aspect = (float)width / (float)height, t = 1.0f / tanf(0.5f), nn = 0.5f, fa = 60.0f;
    const float proj[16] = {t / aspect,
                            0,
                            0,
                            0,
                            0,
                            t,
                            0,
                            0,
                            0,
                            0,
                            (fa + nn) / (nn - fa),
                            -1,
                            0,
                            0,
                            2 * fa * nn / (nn - fa),
                            0};
    const float eye[3] = {7.0f, 6.0f, 9.0f}, at[3] = {0, 0, 0};
    float view[16], mvp[16];
    look_at(view, eye, at);
    mul(mvp, proj, view);
    glEnable(GL_DEPTH_TEST);
    for (int f = 0; f < frames; ++f) {
        if (f == 0) {
            glClearColor(0.2f, 0.2f, 0.2f, 1.0f);
            glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
            eglSwapBuffers(ed, surf);
            continue;
        }
        /* A low directional light: an orthographic view over the ground. */
        const float a = 0.7f + 0.35f * (float)f;
        const float dir[3] = {-cosf(a) * 0.8f, -0.45f, -sinf(a) * 0.8f};
        const float leye[3] = {-dir[0] * 20.0f, -dir[1] * 20.0f, -dir[2] * 20.0f};
        float lview[16], lmvp[16];
        look_at(lview, leye, at);
        const float r = 13.0f, ln = 1.0f, lf = 45.0f;
        const float ortho[16] = {
            1 / r, 0, 0, 0, 0, 1 / r, 0, 0, 0, 0, -2 / (lf - ln), 0, 0, 0, -(lf + ln) / (lf - ln),
            1};
        mul(lmvp, ortho, lview);

        glBindFramebuffer(GL_FRAMEBUFFER, fbo);
        glViewport(0, 0, S, S);
        glClear(GL_DEPTH_BUFFER_BIT);
        glUseProgram(depth_prog);
        glUniformMatrix4fv(glGetUniformLocation(depth_prog, "light_mvp"), 1, GL_FALSE, lmvp);
        if (bias) {
            glEnable(GL_POLYGON_OFFSET_FILL);
            glPolygonOffset(2.0f, 4.0f);
        }
        glDrawArrays(GL_TRIANGLES, 0, nverts);
        glDisable(GL_POLYGON_OFFSET_FILL);

        glBindFramebuffer(GL_FRAMEBUFFER, 0);
        glViewport(0, 0, width, height);
        glClearColor(0.55f, 0.7f, 0.9f, 1.0f);
        glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
        glUseProgram(prog);
        glUniformMatrix4fv(glGetUniformLocation(prog, "mvp"), 1, GL_FALSE, mvp);
        glUniformMatrix4fv(glGetUniformLocation(prog, "light_mvp"), 1, GL_FALSE, lmvp);
        const float l = sqrtf(dir[0] * dir[0] + dir[1] * dir[1] + dir[2] * dir[2]);
        glUniform3f(glGetUniformLocation(prog, "light_dir"), dir[0] / l, dir[1] / l, dir[2] / l);
        glDrawArrays(GL_TRIANGLES, 0, nverts);
        eglSwapBuffers(ed, surf);
    }
    scene::close_window(window);
    return 0;
}
