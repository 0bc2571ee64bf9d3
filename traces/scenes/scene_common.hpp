// What every scene program shares: errors, shader compilation, 4x4 matrix
// products and a hash for deterministic pseudo-random values. Include it
// after the GL header the scene uses (GLES2/gl2.h or GL/glcorearb.h: they
// declare the same shader functions).
#pragma once

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <initializer_list>
#include <utility>

namespace scene {

// The program's name in error messages; main() sets it first.
inline const char* program_name = "scene";

[[noreturn]] inline void die(const char* what) {
    std::fprintf(stderr, "%s: %s\n", program_name, what);
    std::exit(1);
}

inline GLuint shader(GLenum type, const char* src) {
    GLuint s = glCreateShader(type);
    glShaderSource(s, 1, &src, nullptr);
    glCompileShader(s);
    GLint ok = 0;
    glGetShaderiv(s, GL_COMPILE_STATUS, &ok);
    if (!ok) {
        char log[2048];
        glGetShaderInfoLog(s, sizeof log, nullptr, log);
        std::fprintf(stderr, "%s\n", log);
        die("shader did not compile");
    }
    return s;
}

// out = a * b, column-major 4x4 (out may be a or b).
inline void mul(float* out, const float* a, const float* b) {
    float r[16];
    for (int c = 0; c < 4; ++c)
        for (int row = 0; row < 4; ++row) {
            float acc = 0;
            for (int k = 0; k < 4; ++k) acc += a[k * 4 + row] * b[c * 4 + k];
            r[c * 4 + row] = acc;
        }
    std::memcpy(out, r, sizeof r);
}

// A program from a vertex and a fragment shader, with attribute locations
// bound before linking ({location, name} pairs).
inline GLuint program(const char* vs, const char* fs,
                      std::initializer_list<std::pair<GLuint, const char*>> attribs = {}) {
    GLuint p = glCreateProgram();
    glAttachShader(p, shader(GL_VERTEX_SHADER, vs));
    glAttachShader(p, shader(GL_FRAGMENT_SHADER, fs));
    for (const auto& [location, name] : attribs) glBindAttribLocation(p, location, name);
    glLinkProgram(p);
    GLint ok = 0;
    glGetProgramiv(p, GL_LINK_STATUS, &ok);
    if (!ok) die("program did not link");
    return p;
}

// The view-projection of an eye at (0, ey, ez) pitched down to look at the
// origin (view = rotate_x(atan(ey / ez)) * translate(-eye)), through a
// perspective of vertical half-angle half_fov (radians), aspect, near nn and
// far fa (column-major).
inline void look_down(float* vp, float half_fov, float aspect, float nn, float fa, float ey,
                      float ez) {
    const float t = 1.0f / std::tan(half_fov);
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
    const float l = std::sqrt(ey * ey + ez * ez), c = ez / l, s = ey / l;
    const float view[16] = {
        1, 0, 0, 0, 0, c, s, 0, 0, -s, c, 0, 0, -c * ey + s * ez, -s * ey - c * ez, 1};
    mul(vp, proj, view);
}

// A UV sphere of `rings` x `segments` quads as triangles, each vertex given
// to vtx(x, y, z, nx, ny, nz).
template <typename Vtx>
void sphere(Vtx&& vtx, float cx, float cy, float cz, float r, int segments, int rings) {
    for (int i = 0; i < rings; ++i)
        for (int j = 0; j < segments; ++j) {
            float p[4][3];
            const int ii[4] = {i, i + 1, i + 1, i}, jj[4] = {j, j, j + 1, j + 1};
            for (int k = 0; k < 4; ++k) {
                const float ph =
                    3.14159265f * static_cast<float>(ii[k]) / static_cast<float>(rings);
                const float th =
                    6.2831853f * static_cast<float>(jj[k]) / static_cast<float>(segments);
                p[k][0] = std::sin(ph) * std::cos(th), p[k][1] = std::cos(ph),
                p[k][2] = std::sin(ph) * std::sin(th);
            }
            const int tri[6] = {0, 2, 1, 0, 3, 2};
            for (int k = 0; k < 6; ++k) {
                const float* q = p[tri[k]];
                vtx(cx + r * q[0], cy + r * q[1], cz + r * q[2], q[0], q[1], q[2]);
            }
        }
}

#ifdef GL_VERSION_3_0
// A vertex array object over n interleaved vertices of position (attribute
// 0) and normal (attribute 1), three floats each, left bound.
inline GLuint pos_nrm_vao(const GLfloat* verts, int n) {
    GLuint vao, vbo;
    glGenVertexArrays(1, &vao);
    glBindVertexArray(vao);
    glGenBuffers(1, &vbo);
    glBindBuffer(GL_ARRAY_BUFFER, vbo);
    glBufferData(GL_ARRAY_BUFFER, (GLsizeiptr)(n * 6 * (int)sizeof(GLfloat)), verts,
                 GL_STATIC_DRAW);
    glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 6 * sizeof(GLfloat), 0);
    glVertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, 6 * sizeof(GLfloat),
                          (const void*)(3 * sizeof(GLfloat)));
    glEnableVertexAttribArray(0);
    glEnableVertexAttribArray(1);
    return vao;
}
#endif

#ifdef GL_MODELVIEW
// Compatibility profile: the viewport and an orthographic projection in
// window pixels (x from 0 to width, y from 0 to height), modelview identity.
inline void pixel_projection(int width, int height) {
    glViewport(0, 0, width, height);
    glMatrixMode(GL_PROJECTION);
    glLoadIdentity();
    glOrtho(0, width, 0, height, -1, 1);
    glMatrixMode(GL_MODELVIEW);
    glLoadIdentity();
}
#endif

// A deterministic hash of x in [0, 1).
inline float hash(unsigned x) {
    x ^= x >> 16;
    x *= 0x7feb352du;
    x ^= x >> 15;
    x *= 0x846ca68bu;
    x ^= x >> 16;
    return static_cast<float>(x & 0xffffff) / 16777216.0f;
}

}  // namespace scene

#include <EGL/egl.h>
#include <EGL/eglext.h>
#include <X11/Xlib.h>

#include <initializer_list>

namespace scene {

struct Window {
    Display* dpy;
    ::Window win;
    EGLDisplay display;
    EGLSurface surface;
    EGLContext context;
};

// An X11 window with a current EGL context: OpenGL ES 2.0, or with
// `desktop` an OpenGL major.minor core context (a compatibility-profile one
// with `compatibility`); an RGB888 config with `depth_bits` of depth (0:
// none asked); `surface_attribs` for eglCreateWindowSurface (nullptr: none).
inline Window egl_window(int width, int height, bool desktop, int major, int minor, int depth_bits,
                         const EGLint* surface_attribs = nullptr, bool compatibility = false) {
    Window w{};
    w.dpy = XOpenDisplay(nullptr);
    if (!w.dpy) die("cannot open the X display");
    w.win = XCreateSimpleWindow(w.dpy, DefaultRootWindow(w.dpy), 0, 0, unsigned(width),
                                unsigned(height), 0, 0, 0);
    XMapWindow(w.dpy, w.win);
    XFlush(w.dpy);
    w.display = eglGetDisplay(reinterpret_cast<EGLNativeDisplayType>(w.dpy));
    if (w.display == EGL_NO_DISPLAY || !eglInitialize(w.display, nullptr, nullptr))
        die("eglInitialize failed");
    EGLint attrs[16];
    int k = 0;
    for (EGLint a : {EGL_RED_SIZE, 8, EGL_GREEN_SIZE, 8, EGL_BLUE_SIZE, 8}) attrs[k++] = a;
    if (depth_bits) attrs[k++] = EGL_DEPTH_SIZE, attrs[k++] = depth_bits;
    for (EGLint a : {EGL_RENDERABLE_TYPE, desktop ? EGL_OPENGL_BIT : EGL_OPENGL_ES2_BIT,
                     EGL_SURFACE_TYPE, EGL_WINDOW_BIT, EGL_NONE})
        attrs[k++] = a;
    EGLConfig cfg;
    EGLint n = 0;
    if (!eglChooseConfig(w.display, attrs, &cfg, 1, &n) || n < 1) die("no EGL config");
    if (!eglBindAPI(desktop ? EGL_OPENGL_API : EGL_OPENGL_ES_API)) die("eglBindAPI failed");
    const EGLint es[] = {EGL_CONTEXT_CLIENT_VERSION, 2, EGL_NONE};
    const EGLint gl[] = {EGL_CONTEXT_MAJOR_VERSION,
                         major,
                         EGL_CONTEXT_MINOR_VERSION,
                         minor,
                         EGL_CONTEXT_OPENGL_PROFILE_MASK,
                         compatibility ? EGL_CONTEXT_OPENGL_COMPATIBILITY_PROFILE_BIT
                                       : EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT,
                         EGL_NONE};
    w.context = eglCreateContext(w.display, cfg, EGL_NO_CONTEXT, desktop ? gl : es);
    w.surface = eglCreateWindowSurface(w.display, cfg, static_cast<EGLNativeWindowType>(w.win),
                                       surface_attribs);
    if (w.context == EGL_NO_CONTEXT || w.surface == EGL_NO_SURFACE ||
        !eglMakeCurrent(w.display, w.surface, w.surface, w.context))
        die("no EGL context of the kind asked for");
    return w;
}

inline void close_window(const Window& w) {
    eglMakeCurrent(w.display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    eglDestroySurface(w.display, w.surface);
    eglDestroyContext(w.display, w.context);
    eglTerminate(w.display);
    XDestroyWindow(w.dpy, w.win);
    XCloseDisplay(w.dpy);
}

#ifdef GLX_H
// The first GLX config that `attrs` choose (`what` names it in the error),
// and a mapped width x height X window of its visual. The caller frees the
// configs with XFree.
inline GLXFBConfig* glx_config_window(Display* dpy, const int* attrs, int width, int height,
                                      const char* what, ::Window& win) {
    int n = 0;
    GLXFBConfig* fbc = glXChooseFBConfig(dpy, DefaultScreen(dpy), attrs, &n);
    if (!fbc || n < 1) die(what);
    XVisualInfo* vi = glXGetVisualFromFBConfig(dpy, fbc[0]);
    if (!vi) die("no visual for the GLX config");
    XSetWindowAttributes swa;
    std::memset(&swa, 0, sizeof swa);
    swa.colormap = XCreateColormap(dpy, RootWindow(dpy, vi->screen), vi->visual, AllocNone);
    win = XCreateWindow(dpy, RootWindow(dpy, vi->screen), 0, 0, unsigned(width), unsigned(height),
                        0, vi->depth, InputOutput, vi->visual, CWColormap, &swa);
    XMapWindow(dpy, win);
    XFlush(dpy);
    XFree(vi);
    return fbc;
}
#endif

}  // namespace scene
