/* MSAA against SSAA, for the question "why is MSAA cheaper than SSAA, and
 * why does it fit deferred shading badly?". OpenGL 3.3 core on an X11
 * window through EGL (captured by traces/capture.sh under Xvfb).
 *
 *   antialiasing MODE [FRAMES] [WIDTH HEIGHT]
 *   MODE: none | msaa4 | ssaa4 | deferred | msaa4-deferred
 *
 * The scene: a ground plane, a row of spheres and a wheel of thin spokes
 * turning in front of them (edges at every angle), lit by a directional
 * light and four point lights.
 *
 * none            forward shading straight into the window.
 * msaa4           forward shading into 4x multisample colour and depth
 *                 renderbuffers, resolved into the window with
 *                 glBlitFramebuffer: one shader invocation a pixel, depth
 *                 and colour stored per sample.
 * ssaa4           forward shading into a 2W x 2H colour texture and depth
 *                 renderbuffer, downsampled into the window by a LINEAR
 *                 glBlitFramebuffer (each pixel the average of 2x2): one
 *                 invocation a sample.
 * deferred        a G-buffer (RGBA16F position, RGBA16F normal, RGBA8
 *                 albedo) and a full-screen lighting pass, single-sampled.
 * msaa4-deferred  the same G-buffer as 4x multisample textures
 *                 (GL_TEXTURE_2D_MULTISAMPLE); the lighting pass reads every
 *                 sample with texelFetch(sampler2DMS, p, s), lights each and
 *                 averages them: four times the G-buffer and four times the
 *                 lighting.
 *
 * Frame 0 is a plain grey clear (the first frame shown in a new X11 EGL
 * window replays blank; see traces/reference-notes.tsv); the wheel turns a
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

static GLuint program(const char* vs, const char* fs) {
    return scene::program(vs, fs, {{0, "pos"}, {1, "nrm"}});
}

static const char* kVs =
    "#version 330 core\n"
    "in vec3 pos;\n"
    "in vec3 nrm;\n"
    "uniform mat4 vp;\n"
    "uniform mat4 model;\n"
    "out vec3 v_pos;\n"
    "out vec3 v_nrm;\n"
    "void main() {\n"
    "    vec4 p = model * vec4(pos, 1.0);\n"
    "    v_pos = p.xyz;\n"
    "    v_nrm = mat3(model) * nrm;\n"
    "    gl_Position = vp * p;\n"
    "}\n";

/* The shading every mode uses. */
static const char* kShade =
    "uniform vec3 eye;\n"
    "uniform vec4 lights[4];\n"
    "uniform vec3 colors[4];\n"
    "vec3 shade(vec3 p, vec3 n, vec3 albedo) {\n"
    "    vec3 c = albedo * (0.12 + 0.6 * max(dot(n, normalize(vec3(0.3, 1.0, 0.5))), 0.0));\n"
    "    vec3 v = normalize(eye - p);\n"
    "    for (int i = 0; i < 4; ++i) {\n"
    "        vec3 d = lights[i].xyz - p;\n"
    "        float dist = length(d);\n"
    "        vec3 l = d / dist;\n"
    "        float fall = max(1.0 - dist / lights[i].w, 0.0);\n"
    "        float spec = pow(max(dot(n, normalize(l + v)), 0.0), 32.0);\n"
    "        c += colors[i] * fall * fall * (albedo * max(dot(n, l), 0.0) + 0.5 * spec);\n"
    "    }\n"
    "    return c / (c + 1.0);\n"
    "}\n";

static const char* kForwardFs =
    "#version 330 core\n"
    "%s"
    "uniform vec3 albedo;\n"
    "in vec3 v_pos;\n"
    "in vec3 v_nrm;\n"
    "layout(location = 0) out vec4 out0;\n"
    "void main() { out0 = vec4(shade(v_pos, normalize(v_nrm), albedo), 1.0); }\n";

static const char* kGbufferFs =
    "#version 330 core\n"
    "uniform vec3 albedo;\n"
    "in vec3 v_pos;\n"
    "in vec3 v_nrm;\n"
    "layout(location = 0) out vec4 out0;\n"
    "layout(location = 1) out vec4 out1;\n"
    "layout(location = 2) out vec4 out2;\n"
    "void main() {\n"
    "    out0 = vec4(v_pos, 1.0);\n"
    "    out1 = vec4(normalize(v_nrm), 0.0);\n"
    "    out2 = vec4(albedo, 1.0);\n"
    "}\n";

static const char* kFullscreenVs =
    "#version 330 core\n"
    "const vec2 corners[3] = vec2[3](vec2(-1.0, -1.0), vec2(3.0, -1.0), vec2(-1.0, 3.0));\n"
    "void main() { gl_Position = vec4(corners[gl_VertexID], 0.0, 1.0); }\n";

/* %s: the shading; %s: the sampler type; %s: the per-sample loop head. */
static const char* kLightingFs =
    "#version 330 core\n"
    "%s"
    "uniform %s g_pos;\n"
    "uniform %s g_nrm;\n"
    "uniform %s g_albedo;\n"
    "uniform vec3 background;\n"
    "layout(location = 0) out vec4 out0;\n"
    "void main() {\n"
    "    ivec2 px = ivec2(gl_FragCoord.xy);\n"
    "    vec3 sum = vec3(0.0);\n"
    "    for (int s = 0; s < %d; ++s) {\n"
    "        vec4 p = texelFetch(g_pos, px, s);\n"
    "        if (p.w == 0.0) { sum += background; continue; }\n"
    "        sum += shade(p.xyz, texelFetch(g_nrm, px, s).xyz, texelFetch(g_albedo, px, s).rgb);\n"
    "    }\n"
    "    out0 = vec4(sum / %d.0, 1.0);\n"
    "}\n";

/* Geometry: ground, spheres and the wheel, 6 floats a vertex. */
constexpr int SEG = 16, RINGS = 8, SPHERE = SEG * RINGS * 6, SPOKES = 20;
static GLfloat verts[(6 + 5 * SPHERE + SPOKES * 3) * 6];
static int nverts = 0;
static void vtx(float x, float y, float z, float nx, float ny, float nz) {
    GLfloat* v = &verts[nverts++ * 6];
    v[0] = x, v[1] = y, v[2] = z, v[3] = nx, v[4] = ny, v[5] = nz;
}

int main(int argc, char** argv) {
    scene::program_name = "antialiasing";
    if (argc < 2) die("usage: antialiasing MODE [FRAMES] [WIDTH HEIGHT]");
    const char* mode = argv[1];
    const int msaa = !strcmp(mode, "msaa4") || !strcmp(mode, "msaa4-deferred");
    const int ssaa = !strcmp(mode, "ssaa4");
    const int deferred = !strcmp(mode, "deferred") || !strcmp(mode, "msaa4-deferred");
    if (!msaa && !ssaa && !deferred && strcmp(mode, "none"))
        die("MODE: none, msaa4, ssaa4, deferred or msaa4-deferred");
    const int frames = argc > 2 ? atoi(argv[2]) : 4;
    const int width = argc > 4 ? atoi(argv[3]) : 160, height = argc > 4 ? atoi(argv[4]) : 120;
    const int samples = msaa ? 4 : 1;

    const scene::Window window = scene::egl_window(width, height, true, 3, 3, 24);
    EGLDisplay ed = window.display;
    EGLSurface surf = window.surface;

    char fs[8192];
    GLuint geo, light_pass = 0;
    if (!deferred) {
        snprintf(fs, sizeof fs, kForwardFs, kShade);
        geo = program(kVs, fs);
    } else {
        geo = program(kVs, kGbufferFs);
        const char* sampler = msaa ? "sampler2DMS" : "sampler2D";
        snprintf(fs, sizeof fs, kLightingFs, kShade, sampler, sampler, sampler, samples, samples);
        /* sampler2D's texelFetch takes a level where sampler2DMS takes a
         * sample: with one sample, s is level 0. */
        light_pass = program(kFullscreenVs, fs);
    }

    /* Ground (first 6 vertices), five spheres, then the wheel's spokes:
     * thin triangles from near the hub to the rim, in the z = 0 plane. */
    vtx(-8, 0, 8, 0, 1, 0), vtx(8, 0, 8, 0, 1, 0), vtx(8, 0, -8, 0, 1, 0);
    vtx(-8, 0, 8, 0, 1, 0), vtx(8, 0, -8, 0, 1, 0), vtx(-8, 0, -8, 0, 1, 0);
    for (int i = 0; i < 5; ++i)
        scene::sphere(vtx, -4.0f + 2.0f * (float)i, 0.7f, -2.5f, 0.7f, SEG, RINGS);
    const int first_spoke = nverts;
    for (int k = 0; k < SPOKES; ++k) {
        const float a = 6.2831853f * (float)k / SPOKES, w = 0.035f;
        vtx(0.25f * cosf(a - w * 4), 0.25f * sinf(a - w * 4), 0, 0, 0, 1);
        vtx(2.2f * cosf(a), 2.2f * sinf(a), 0, 0, 0, 1);
        vtx(0.25f * cosf(a + w * 4), 0.25f * sinf(a + w * 4), 0, 0, 0, 1);
    }
    const GLuint vao = scene::pos_nrm_vao(verts, nverts);

    /* The offscreen framebuffer each mode but `none` draws into. */
    GLuint fbo = 0, rb[2], gtex[3];
    const int fw = ssaa ? 2 * width : width, fh = ssaa ? 2 * height : height;
    if (msaa || ssaa || deferred) {
        glGenFramebuffers(1, &fbo);
        glBindFramebuffer(GL_FRAMEBUFFER, fbo);
        glGenRenderbuffers(2, rb);
        glBindRenderbuffer(GL_RENDERBUFFER, rb[1]);
        glRenderbufferStorageMultisample(GL_RENDERBUFFER, msaa ? samples : 0, GL_DEPTH_COMPONENT24,
                                         fw, fh);
        glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, rb[1]);
        if (!deferred) {
            glBindRenderbuffer(GL_RENDERBUFFER, rb[0]);
            glRenderbufferStorageMultisample(GL_RENDERBUFFER, msaa ? samples : 0, GL_RGBA8, fw, fh);
            glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, rb[0]);
        } else {
            const GLenum formats[3] = {GL_RGBA16F, GL_RGBA16F, GL_RGBA8};
            glGenTextures(3, gtex);
            for (int k = 0; k < 3; ++k) {
                glActiveTexture(GL_TEXTURE0 + k);
                if (msaa) {
                    glBindTexture(GL_TEXTURE_2D_MULTISAMPLE, gtex[k]);
                    glTexImage2DMultisample(GL_TEXTURE_2D_MULTISAMPLE, samples, formats[k], fw, fh,
                                            GL_TRUE);
                    glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0 + k,
                                           GL_TEXTURE_2D_MULTISAMPLE, gtex[k], 0);
                } else {
                    glBindTexture(GL_TEXTURE_2D, gtex[k]);
                    glTexImage2D(GL_TEXTURE_2D, 0, (GLint)formats[k], fw, fh, 0, GL_RGBA, GL_FLOAT,
                                 NULL);
                    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
                    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
                    glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0 + k, GL_TEXTURE_2D,
                                           gtex[k], 0);
                }
            }
            const GLenum bufs[3] = {GL_COLOR_ATTACHMENT0, GL_COLOR_ATTACHMENT1,
                                    GL_COLOR_ATTACHMENT2};
            glDrawBuffers(3, bufs);
        }
        if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
            die("framebuffer incomplete");
        glBindFramebuffer(GL_FRAMEBUFFER, 0);
    }

    /* The eye at (0, 3, 7) looking down atan(3 / 7) towards the origin. */
    const float ey = 3.0f, ez = 7.0f;
    float vp[16];
    scene::look_down(vp, 0.45f, (float)width / (float)height, 0.5f, 40.0f, ey, ez);
    const float identity[16] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
    const GLfloat lights[16] = {-3, 1.5f, 0, 5, 3, 1.5f, 0, 5, 0, 2.5f, 2, 6, 0, 0.8f, -4, 5};
    const GLfloat colors[12] = {1.0f, 0.6f, 0.3f, 0.3f, 0.6f, 1.0f,
                                0.8f, 0.8f, 0.8f, 0.5f, 1.0f, 0.5f};
    const GLfloat background[3] = {0.05f, 0.06f, 0.09f};

    glEnable(GL_DEPTH_TEST);
    for (int f = 0; f < frames; ++f) {
        if (f == 0) {
            glClearColor(0.2f, 0.2f, 0.2f, 1.0f);
            glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
            eglSwapBuffers(ed, surf);
            continue;
        }
        glBindFramebuffer(GL_FRAMEBUFFER, fbo);
        glViewport(0, 0, fw, fh);
        if (deferred)
            glClearColor(0.0f, 0.0f, 0.0f, 0.0f);
        else
            glClearColor(background[0], background[1], background[2], 1.0f);
        glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
        glUseProgram(geo);
        glUniformMatrix4fv(glGetUniformLocation(geo, "vp"), 1, GL_FALSE, vp);
        if (!deferred) {
            glUniform3f(glGetUniformLocation(geo, "eye"), 0.0f, ey, ez);
            glUniform4fv(glGetUniformLocation(geo, "lights"), 4, lights);
            glUniform3fv(glGetUniformLocation(geo, "colors"), 4, colors);
        }
        glBindVertexArray(vao);
        /* Ground and spheres. */
        glUniformMatrix4fv(glGetUniformLocation(geo, "model"), 1, GL_FALSE, identity);
        glUniform3f(glGetUniformLocation(geo, "albedo"), 0.55f, 0.55f, 0.5f);
        glDrawArrays(GL_TRIANGLES, 0, 6);
        glUniform3f(glGetUniformLocation(geo, "albedo"), 0.35f, 0.5f, 0.8f);
        glDrawArrays(GL_TRIANGLES, 6, first_spoke - 6);
        /* The wheel: turned about its axis, standing at (0, 2.4, 0.5). */
        const float a = 0.07f * (float)f, ca = cosf(a), sa = sinf(a);
        const float model[16] = {ca, sa, 0, 0, -sa, ca, 0, 0, 0, 0, 1, 0, 0, 2.4f, 0.5f, 1};
        glUniformMatrix4fv(glGetUniformLocation(geo, "model"), 1, GL_FALSE, model);
        glUniform3f(glGetUniformLocation(geo, "albedo"), 0.95f, 0.9f, 0.75f);
        glDrawArrays(GL_TRIANGLES, first_spoke, nverts - first_spoke);

        if (deferred) {
            glBindFramebuffer(GL_FRAMEBUFFER, 0);
            glViewport(0, 0, width, height);
            glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
            glDisable(GL_DEPTH_TEST);
            glUseProgram(light_pass);
            glUniform3f(glGetUniformLocation(light_pass, "eye"), 0.0f, ey, ez);
            glUniform4fv(glGetUniformLocation(light_pass, "lights"), 4, lights);
            glUniform3fv(glGetUniformLocation(light_pass, "colors"), 4, colors);
            glUniform3fv(glGetUniformLocation(light_pass, "background"), 1, background);
            glUniform1i(glGetUniformLocation(light_pass, "g_pos"), 0);
            glUniform1i(glGetUniformLocation(light_pass, "g_nrm"), 1);
            glUniform1i(glGetUniformLocation(light_pass, "g_albedo"), 2);
            glDrawArrays(GL_TRIANGLES, 0, 3);
            glEnable(GL_DEPTH_TEST);
        } else if (fbo) {
            /* Resolve (msaa4) or downsample (ssaa4) into the window. */
            glBindFramebuffer(GL_READ_FRAMEBUFFER, fbo);
            glBindFramebuffer(GL_DRAW_FRAMEBUFFER, 0);
            glBlitFramebuffer(0, 0, fw, fh, 0, 0, width, height, GL_COLOR_BUFFER_BIT,
                              ssaa ? GL_LINEAR : GL_NEAREST);
            glBindFramebuffer(GL_FRAMEBUFFER, 0);
        }
        eglSwapBuffers(ed, surf);
    }
    scene::close_window(window);
    return 0;
}
