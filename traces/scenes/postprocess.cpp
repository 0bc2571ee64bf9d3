/* A post-processing chain: bloom, depth of field, tone mapping and sRGB
 * output. OpenGL 3.3 core on an X11 window through EGL with an sRGB colour
 * buffer (EGL_KHR_gl_colorspace; captured by traces/capture.sh under Xvfb).
 *
 *   postprocess [FRAMES] [WIDTH HEIGHT]
 *
 * Pass 1 renders the scene in HDR into an RGBA16F texture with a 24-bit
 * depth texture: a lit ground and a row of spheres, three of them emissive
 * (up to 6x white). Pass 2 keeps what is brighter than 1 at half size
 * (bright pass, with the bilinear filter averaging four pixels); passes 3
 * and 4 blur it with a separable 9-tap Gaussian. Pass 5, into the window:
 * depth of field (a 12-tap disc gather whose radius is the circle of
 * confusion from the depth, focus at the third sphere), plus the bloom,
 * Reinhard tone mapping of the luminance, and GL_FRAMEBUFFER_SRGB so that
 * the ROP stores the result sRGB-encoded. Frame 0 is a plain grey clear (the
 * first frame shown in a new X11 EGL window replays blank; see
 * traces/reference-notes.tsv); the camera moves a fixed step each frame. */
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

#ifndef EGL_GL_COLORSPACE_KHR
#define EGL_GL_COLORSPACE_KHR 0x309D
#define EGL_GL_COLORSPACE_SRGB_KHR 0x3089
#endif

static GLuint program(const char* vs, const char* fs) {
    return scene::program(vs, fs, {{0, "pos"}, {1, "nrm"}});
}

static const char* kSceneVs =
    "#version 330 core\n"
    "in vec3 pos;\n"
    "in vec3 nrm;\n"
    "uniform mat4 mvp;\n"
    "out vec3 v_pos;\n"
    "out vec3 v_nrm;\n"
    "void main() { v_pos = pos; v_nrm = nrm; gl_Position = mvp * vec4(pos, 1.0); }\n";
static const char* kSceneFs =
    "#version 330 core\n"
    "in vec3 v_pos;\n"
    "in vec3 v_nrm;\n"
    "uniform vec3 emissive;\n"
    "uniform vec3 albedo;\n"
    "layout(location = 0) out vec4 hdr;\n"
    "void main() {\n"
    "    vec3 n = normalize(v_nrm);\n"
    "    float d = max(dot(n, normalize(vec3(0.3, 0.8, 0.4))), 0.0);\n"
    "    hdr = vec4(albedo * (0.15 + 1.4 * d) + emissive, 1.0);\n"
    "}\n";
static const char* kQuadVs =
    "#version 330 core\n"
    "const vec2 corners[3] = vec2[3](vec2(-1.0, -1.0), vec2(3.0, -1.0), vec2(-1.0, 3.0));\n"
    "out vec2 uv;\n"
    "void main() { uv = corners[gl_VertexID] * 0.5 + 0.5; gl_Position = vec4(corners[gl_VertexID], "
    "0.0, 1.0); }\n";
static const char* kBrightFs =
    "#version 330 core\n"
    "in vec2 uv;\n"
    "uniform sampler2D image;\n"
    "layout(location = 0) out vec4 o;\n"
    "void main() { vec3 c = texture(image, uv).rgb; o = vec4(max(c - vec3(1.0), vec3(0.0)), 1.0); "
    "}\n";
static const char* kBlurFs =
    "#version 330 core\n"
    "in vec2 uv;\n"
    "uniform sampler2D image;\n"
    "uniform vec2 step_uv;\n"
    "layout(location = 0) out vec4 o;\n"
    "const float w[5] = float[5](0.227027, 0.194595, 0.121622, 0.054054, 0.016216);\n"
    "void main() {\n"
    "    vec3 c = texture(image, uv).rgb * w[0];\n"
    "    for (int i = 1; i < 5; ++i) {\n"
    "        c += texture(image, uv + step_uv * float(i)).rgb * w[i];\n"
    "        c += texture(image, uv - step_uv * float(i)).rgb * w[i];\n"
    "    }\n"
    "    o = vec4(c, 1.0);\n"
    "}\n";
static const char* kCompositeFs =
    "#version 330 core\n"
    "in vec2 uv;\n"
    "uniform sampler2D image;\n"
    "uniform sampler2D depth;\n"
    "uniform sampler2D bloom;\n"
    "uniform vec2 texel;\n"
    "uniform float focus;\n"
    "layout(location = 0) out vec4 o;\n"
    "const vec2 disc[12] = vec2[12](vec2(1.0, 0.0), vec2(0.5, 0.866), vec2(-0.5, 0.866), "
    "vec2(-1.0, 0.0),\n"
    "    vec2(-0.5, -0.866), vec2(0.5, -0.866), vec2(0.5, 0.0), vec2(0.25, 0.433), vec2(-0.25, "
    "0.433),\n"
    "    vec2(-0.5, 0.0), vec2(-0.25, -0.433), vec2(0.25, -0.433));\n"
    "float linear_depth(float d) { float z = d * 2.0 - 1.0; return 2.0 * 0.5 * 40.0 / (40.0 + 0.5 "
    "- z * (40.0 - 0.5)); }\n"
    "void main() {\n"
    "    float coc = clamp(abs(linear_depth(texture(depth, uv).r) - focus) * 0.35, 0.0, 3.0);\n"
    "    vec3 c = texture(image, uv).rgb;\n"
    "    for (int i = 0; i < 12; ++i) c += texture(image, uv + disc[i] * coc * texel).rgb;\n"
    "    c /= 13.0;\n"
    "    c += 0.8 * texture(bloom, uv).rgb;\n"
    "    float l = dot(c, vec3(0.2126, 0.7152, 0.0722));\n"
    "    c *= (l / (1.0 + l)) / max(l, 1e-4);\n"
    "    o = vec4(c, 1.0);\n"
    "}\n";

constexpr int SEG = 16, RINGS = 8;
static GLfloat verts[(6 + 7 * SEG * RINGS * 6) * 6];
static int nverts = 0;
static void vtx(float x, float y, float z, float nx, float ny, float nz) {
    GLfloat* v = &verts[nverts++ * 6];
    v[0] = x, v[1] = y, v[2] = z, v[3] = nx, v[4] = ny, v[5] = nz;
}
static void sphere(float cx, float cy, float cz, float r) {
    scene::sphere(vtx, cx, cy, cz, r, SEG, RINGS);
}

static GLuint texture(GLenum internal, GLenum format, GLenum type, int w, int h, GLenum filter) {
    GLuint t;
    glGenTextures(1, &t);
    glBindTexture(GL_TEXTURE_2D, t);
    glTexImage2D(GL_TEXTURE_2D, 0, (GLint)internal, w, h, 0, format, type, NULL);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, (GLint)filter);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, (GLint)filter);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
    return t;
}

static GLuint framebuffer(GLuint color, GLuint depth) {
    GLuint f;
    glGenFramebuffers(1, &f);
    glBindFramebuffer(GL_FRAMEBUFFER, f);
    glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, color, 0);
    if (depth) glFramebufferTexture2D(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_TEXTURE_2D, depth, 0);
    if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
        die("framebuffer incomplete");
    return f;
}

int main(int argc, char** argv) {
    scene::program_name = "postprocess";
    const int frames = argc > 1 ? atoi(argv[1]) : 4;
    const int width = argc > 3 ? atoi(argv[2]) : 160, height = argc > 3 ? atoi(argv[3]) : 120;
    const EGLint surf_attrs[] = {EGL_GL_COLORSPACE_KHR, EGL_GL_COLORSPACE_SRGB_KHR, EGL_NONE};
    const scene::Window window = scene::egl_window(width, height, true, 3, 3, 0, surf_attrs);
    EGLDisplay ed = window.display;
    EGLSurface surf = window.surface;

    const GLuint scene = program(kSceneVs, kSceneFs), bright = program(kQuadVs, kBrightFs);
    const GLuint blur = program(kQuadVs, kBlurFs), composite = program(kQuadVs, kCompositeFs);
    vtx(-20, 0, 20, 0, 1, 0), vtx(20, 0, 20, 0, 1, 0), vtx(20, 0, -20, 0, 1, 0);
    vtx(-20, 0, 20, 0, 1, 0), vtx(20, 0, -20, 0, 1, 0), vtx(-20, 0, -20, 0, 1, 0);
    for (int k = 0; k < 7; ++k)
        sphere(-4.5f + 1.5f * (float)k, 0.7f, -2.0f - 3.0f * (float)k, 0.7f);
    const GLuint vao = scene::pos_nrm_vao(verts, nverts);

    const int hw = width / 2, hh = height / 2;
    const GLuint hdr = texture(GL_RGBA16F, GL_RGBA, GL_HALF_FLOAT, width, height, GL_LINEAR);
    const GLuint depth = texture(GL_DEPTH_COMPONENT24, GL_DEPTH_COMPONENT, GL_UNSIGNED_INT, width,
                                 height, GL_NEAREST);
    const GLuint half0 = texture(GL_RGBA16F, GL_RGBA, GL_HALF_FLOAT, hw, hh, GL_LINEAR);
    const GLuint half1 = texture(GL_RGBA16F, GL_RGBA, GL_HALF_FLOAT, hw, hh, GL_LINEAR);
    const GLuint f_hdr = framebuffer(hdr, depth), f_half0 = framebuffer(half0, 0),
                 f_half1 = framebuffer(half1, 0);
    glBindFramebuffer(GL_FRAMEBUFFER, 0);

    const float aspect = (float)width / (float)height, t = 1.0f / tanf(0.45f), nn = 0.5f,
                fa = 40.0f;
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
    for (int f = 0; f < frames; ++f) {
        if (f == 0) {
            glClearColor(0.2f, 0.2f, 0.2f, 1.0f);
            glClear(GL_COLOR_BUFFER_BIT);
            eglSwapBuffers(ed, surf);
            continue;
        }
        /* Eye at (0.6 f, 2.2, 4), pitched down a little. */
        const float c = cosf(0.25f), s = sinf(0.25f), ex = 0.6f * (float)f, ey = 2.2f, ez = 4.0f;
        const float view[16] = {
            1, 0, 0, 0, 0, c, s, 0, 0, -s, c, 0, -ex, -c * ey + s * ez, -s * ey - c * ez, 1};
        float mvp[16];
        mul(mvp, proj, view);
        /* Pass 1: the HDR scene. */
        glBindFramebuffer(GL_FRAMEBUFFER, f_hdr);
        glViewport(0, 0, width, height);
        glEnable(GL_DEPTH_TEST);
        glClearColor(0.3f, 0.45f, 0.8f, 1.0f);
        glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
        glUseProgram(scene);
        glUniformMatrix4fv(glGetUniformLocation(scene, "mvp"), 1, GL_FALSE, mvp);
        const GLint em = glGetUniformLocation(scene, "emissive"),
                    al = glGetUniformLocation(scene, "albedo");
        glUniform3f(em, 0, 0, 0);
        glUniform3f(al, 0.45f, 0.42f, 0.38f);
        glDrawArrays(GL_TRIANGLES, 0, 6);
        const int per = SEG * RINGS * 6;
        for (int k = 0; k < 7; ++k) {
            const float e = (k % 3 == 1) ? 6.0f - (float)k * 0.5f : 0.0f;
            glUniform3f(em, e, e * 0.85f, e * 0.6f);
            glUniform3f(al, 0.2f + 0.1f * (float)k, 0.35f, 0.7f - 0.08f * (float)k);
            glDrawArrays(GL_TRIANGLES, 6 + k * per, per);
        }
        glDisable(GL_DEPTH_TEST);
        /* Passes 2-4: bright pass to half size, then the two blur passes. */
        glViewport(0, 0, hw, hh);
        glBindFramebuffer(GL_FRAMEBUFFER, f_half0);
        glUseProgram(bright);
        glActiveTexture(GL_TEXTURE0);
        glBindTexture(GL_TEXTURE_2D, hdr);
        glUniform1i(glGetUniformLocation(bright, "image"), 0);
        glDrawArrays(GL_TRIANGLES, 0, 3);
        glUseProgram(blur);
        glUniform1i(glGetUniformLocation(blur, "image"), 0);
        glBindFramebuffer(GL_FRAMEBUFFER, f_half1);
        glBindTexture(GL_TEXTURE_2D, half0);
        glUniform2f(glGetUniformLocation(blur, "step_uv"), 1.5f / (float)hw, 0.0f);
        glDrawArrays(GL_TRIANGLES, 0, 3);
        glBindFramebuffer(GL_FRAMEBUFFER, f_half0);
        glBindTexture(GL_TEXTURE_2D, half1);
        glUniform2f(glGetUniformLocation(blur, "step_uv"), 0.0f, 1.5f / (float)hh);
        glDrawArrays(GL_TRIANGLES, 0, 3);
        /* Pass 5: depth of field, bloom, tone mapping, sRGB out. */
        glBindFramebuffer(GL_FRAMEBUFFER, 0);
        glViewport(0, 0, width, height);
        glEnable(GL_FRAMEBUFFER_SRGB);
        glUseProgram(composite);
        glActiveTexture(GL_TEXTURE0);
        glBindTexture(GL_TEXTURE_2D, hdr);
        glActiveTexture(GL_TEXTURE1);
        glBindTexture(GL_TEXTURE_2D, depth);
        glActiveTexture(GL_TEXTURE2);
        glBindTexture(GL_TEXTURE_2D, half0);
        glUniform1i(glGetUniformLocation(composite, "image"), 0);
        glUniform1i(glGetUniformLocation(composite, "depth"), 1);
        glUniform1i(glGetUniformLocation(composite, "bloom"), 2);
        glUniform2f(glGetUniformLocation(composite, "texel"), 1.0f / (float)width,
                    1.0f / (float)height);
        glUniform1f(glGetUniformLocation(composite, "focus"), 11.0f);
        glDrawArrays(GL_TRIANGLES, 0, 3);
        glDisable(GL_FRAMEBUFFER_SRGB);
        eglSwapBuffers(ed, surf);
    }
    scene::close_window(window);
    return 0;
}
