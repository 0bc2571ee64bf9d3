/* Tessellated scenes for the tessellator's captures: OpenGL 4.5 core on an
 * X11 window through EGL (captured by traces/capture.sh under Xvfb).
 *
 *   tessellation [--glx] MODE [FRAMES] [WIDTH HEIGHT]
 *   MODE: terrain | terrain-mip | pn | isolines
 *   --glx: the context through GLX instead of EGL (apitrace trace --api gl)
 *
 * terrain   a grid of quad patches displaced by a float height map; the
 *           control shader sets each edge's level from the distance of the
 *           edge's midpoint to the eye (so shared edges agree and the mesh
 *           stays watertight); quads domain, fractional_odd_spacing; the
 *           evaluation shader fetches the height map.
 * terrain-mip  the terrain with a mipmapped height map (high-frequency
 *           ridges its smaller levels average away, trilinear filtering),
 *           which the evaluation shader samples with texture(): outside the
 *           fragment stage there is no implicit level of detail, so the
 *           lookup is at the base level (GLSL 4.60 §8.9).
 * pn        PN triangles (Vlachos et al. 2001) smoothing an octahedron into a
 *           sphere-like shape, three instances; triangles domain,
 *           fractional_even_spacing; the level grows every frame.
 * isolines  cubic Bezier curve patches, each drawn as a fan of isolines;
 *           equal_spacing.
 *
 * Every mode uses a vertex array object, a std140 uniform block bound with
 * glUniformBlockBinding/glBindBufferBase, and glPatchParameteri. terrain
 * also uses immutable texture storage, an RGBA32F texture and a sampler
 * object; pn an instanced draw. Frame 0 is a plain grey clear (the first frame
 * shown in a new X11 EGL window replays blank; see
 * traces/reference-notes.tsv). Nothing depends on the clock. */
#define GL_GLEXT_PROTOTYPES 1
#include <EGL/egl.h>
#include <EGL/eglext.h>
#include <GL/glcorearb.h>
#include <GL/glx.h>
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

static GLuint program(const char* vs, const char* tcs, const char* tes, const char* fs) {
    GLuint p = glCreateProgram();
    glAttachShader(p, shader(GL_VERTEX_SHADER, vs));
    glAttachShader(p, shader(GL_TESS_CONTROL_SHADER, tcs));
    glAttachShader(p, shader(GL_TESS_EVALUATION_SHADER, tes));
    glAttachShader(p, shader(GL_FRAGMENT_SHADER, fs));
    glLinkProgram(p);
    GLint ok = 0;
    glGetProgramiv(p, GL_LINK_STATUS, &ok);
    if (!ok) {
        char log[2048];
        glGetProgramInfoLog(p, sizeof log, NULL, log);
        fprintf(stderr, "%s\n", log);
        die("program did not link");
    }
    return p;
}

/* Column-major 4x4 helpers. */
static void perspective(float* m, float fovy, float aspect, float n, float f) {
    const float t = 1.0f / tanf(0.5f * fovy);
    const float p[16] = {
        t / aspect, 0, 0, 0, 0, t, 0, 0, 0, 0, (f + n) / (n - f), -1, 0, 0, 2 * f * n / (n - f), 0};
    memcpy(m, p, sizeof p);
}

/* A view from `eye` towards `at`, y up. */
static void look_at(float* m, const float* eye, const float* at) {
    float f[3] = {at[0] - eye[0], at[1] - eye[1], at[2] - eye[2]};
    float l = sqrtf(f[0] * f[0] + f[1] * f[1] + f[2] * f[2]);
    for (int i = 0; i < 3; ++i) f[i] /= l;
    float s[3] = {f[1] * 0 - f[2] * 1, f[2] * 0 - f[0] * 0, f[0] * 1 - f[1] * 0};
    l = sqrtf(s[0] * s[0] + s[1] * s[1] + s[2] * s[2]);
    for (int i = 0; i < 3; ++i) s[i] /= l;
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

/* The uniform block every mode's shaders declare (std140). */
struct SceneBlock {
    float mvp[16];
    float eye[4];    /* xyz: the eye; w: unused */
    float params[4]; /* x: level scale, y: frame, z, w: mode-specific */
};

static const char* kBlock =
    "layout(std140) uniform Scene {\n"
    "    mat4 mvp;\n"
    "    vec4 eye;\n"
    "    vec4 params;\n"
    "};\n";

static char* with_block(const char* head, const char* body) {
    size_t n = strlen(head) + strlen(kBlock) + strlen(body) + 1;
    char* s = static_cast<char*>(malloc(n));
    snprintf(s, n, "%s%s%s", head, kBlock, body);
    return s;
}

/* ---- terrain ---------------------------------------------------------- */

static const char* kTerrainVs =
    "layout(location = 0) in vec2 ground;\n"
    "out vec2 vground;\n"
    "void main() { vground = ground; }\n";

static const char* kTerrainTcs =
    "layout(vertices = 4) out;\n"
    "in vec2 vground[];\n"
    "out vec2 tground[];\n"
    "float level(vec2 a, vec2 b) {\n"
    "    vec2 m = 0.5 * (a + b);\n"
    "    float d = distance(vec3(m.x, 0.0, m.y), eye.xyz);\n"
    "    return clamp(params.x / d, 1.0, 16.0);\n"
    "}\n"
    "void main() {\n"
    "    tground[gl_InvocationID] = vground[gl_InvocationID];\n"
    "    if (gl_InvocationID == 0) {\n"
    "        /* corners: 0 (u0 v0), 1 (u1 v0), 2 (u1 v1), 3 (u0 v1) */\n"
    "        gl_TessLevelOuter[0] = level(vground[0], vground[3]);\n"
    "        gl_TessLevelOuter[1] = level(vground[0], vground[1]);\n"
    "        gl_TessLevelOuter[2] = level(vground[1], vground[2]);\n"
    "        gl_TessLevelOuter[3] = level(vground[3], vground[2]);\n"
    "        float inner = max(max(gl_TessLevelOuter[0], gl_TessLevelOuter[2]),\n"
    "                          max(gl_TessLevelOuter[1], gl_TessLevelOuter[3]));\n"
    "        gl_TessLevelInner[0] = inner;\n"
    "        gl_TessLevelInner[1] = inner;\n"
    "    }\n"
    "    barrier();\n"
    "}\n";

static const char* kTerrainTes =
    "layout(quads, fractional_odd_spacing, cw) in;\n"
    "in vec2 tground[];\n"
    "uniform sampler2D heightmap;\n"
    "out vec3 wpos;\n"
    "out vec2 uv;\n"
    "void main() {\n"
    "    vec2 a = mix(tground[0], tground[1], gl_TessCoord.x);\n"
    "    vec2 b = mix(tground[3], tground[2], gl_TessCoord.x);\n"
    "    vec2 g = mix(a, b, gl_TessCoord.y);\n"
    "    uv = g / 16.0 + 0.5;\n"
    "    float h = textureLod(heightmap, uv, 0.0).r;\n"
    "    wpos = vec3(g.x, 2.5 * h, g.y);\n"
    "    gl_Position = mvp * vec4(wpos, 1.0);\n"
    "}\n";

/* The same with an implicit level of detail (texture()). */
static const char* kTerrainMipTes =
    "layout(quads, fractional_odd_spacing, cw) in;\n"
    "in vec2 tground[];\n"
    "uniform sampler2D heightmap;\n"
    "out vec3 wpos;\n"
    "out vec2 uv;\n"
    "void main() {\n"
    "    vec2 a = mix(tground[0], tground[1], gl_TessCoord.x);\n"
    "    vec2 b = mix(tground[3], tground[2], gl_TessCoord.x);\n"
    "    vec2 g = mix(a, b, gl_TessCoord.y);\n"
    "    uv = g / 16.0 + 0.5;\n"
    "    float h = texture(heightmap, uv).r;\n"
    "    wpos = vec3(g.x, 2.5 * h, g.y);\n"
    "    gl_Position = mvp * vec4(wpos, 1.0);\n"
    "}\n";

static const char* kTerrainFs =
    "in vec3 wpos;\n"
    "in vec2 uv;\n"
    "uniform sampler2D heightmap;\n"
    "out vec4 color;\n"
    "void main() {\n"
    "    float e = 1.0 / 64.0;\n"
    "    float hx = texture(heightmap, uv + vec2(e, 0.0)).r - texture(heightmap, uv - vec2(e, "
    "0.0)).r;\n"
    "    float hz = texture(heightmap, uv + vec2(0.0, e)).r - texture(heightmap, uv - vec2(0.0, "
    "e)).r;\n"
    "    vec3 n = normalize(vec3(-2.5 * hx, 2.0 * 16.0 * e, -2.5 * hz));\n"
    "    float diffuse = max(dot(n, normalize(vec3(0.4, 0.8, 0.3))), 0.0);\n"
    "    vec3 low = vec3(0.15, 0.45, 0.12), high = vec3(0.85, 0.82, 0.78);\n"
    "    vec3 albedo = mix(low, high, smoothstep(0.6, 1.8, wpos.y));\n"
    "    color = vec4(albedo * (0.25 + 0.75 * diffuse), 1.0);\n"
    "}\n";

/* ---- PN triangles ----------------------------------------------------- */

static const char* kPnVs =
    "layout(location = 0) in vec3 position;\n"
    "layout(location = 1) in vec3 normal;\n"
    "out vec3 vpos;\n"
    "out vec3 vnormal;\n"
    "void main() {\n"
    "    vpos = position + vec3(2.6 * float(gl_InstanceID - 1), 0.0, 0.0);\n"
    "    vnormal = normal;\n"
    "}\n";

/* Control points of the cubic Bezier triangle and the quadratic normal
 * patch, as in Vlachos et al.: the corner control points are the vertices,
 * each edge gets two points projected into the corners' tangent planes. */
static const char* kPnTcs =
    "layout(vertices = 3) out;\n"
    "in vec3 vpos[];\n"
    "in vec3 vnormal[];\n"
    "out vec3 tpos[];\n"
    "out vec3 tnormal[];\n"
    "patch out vec3 b210, b120, b021, b012, b102, b201, b111;\n"
    "patch out vec3 n110, n011, n101;\n"
    "vec3 edge_point(int i, int j) {\n"
    "    vec3 p = vpos[i], q = vpos[j];\n"
    "    return (2.0 * p + q - dot(q - p, vnormal[i]) * vnormal[i]) / 3.0;\n"
    "}\n"
    "vec3 edge_normal(int i, int j) {\n"
    "    vec3 d = vpos[j] - vpos[i];\n"
    "    float v = 2.0 * dot(d, vnormal[i] + vnormal[j]) / dot(d, d);\n"
    "    return normalize(vnormal[i] + vnormal[j] - v * d);\n"
    "}\n"
    "void main() {\n"
    "    tpos[gl_InvocationID] = vpos[gl_InvocationID];\n"
    "    tnormal[gl_InvocationID] = vnormal[gl_InvocationID];\n"
    "    if (gl_InvocationID == 0) {\n"
    "        b210 = edge_point(0, 1); b120 = edge_point(1, 0);\n"
    "        b021 = edge_point(1, 2); b012 = edge_point(2, 1);\n"
    "        b102 = edge_point(2, 0); b201 = edge_point(0, 2);\n"
    "        vec3 e = (b210 + b120 + b021 + b012 + b102 + b201) / 6.0;\n"
    "        vec3 v = (vpos[0] + vpos[1] + vpos[2]) / 3.0;\n"
    "        b111 = e + 0.5 * (e - v);\n"
    "        n110 = edge_normal(0, 1); n011 = edge_normal(1, 2); n101 = edge_normal(2, 0);\n"
    "        float l = params.x;\n"
    "        gl_TessLevelOuter[0] = l;\n"
    "        gl_TessLevelOuter[1] = l;\n"
    "        gl_TessLevelOuter[2] = l;\n"
    "        gl_TessLevelInner[0] = l;\n"
    "    }\n"
    "}\n";

static const char* kPnTes =
    "layout(triangles, fractional_even_spacing, ccw) in;\n"
    "in vec3 tpos[];\n"
    "in vec3 tnormal[];\n"
    "patch in vec3 b210, b120, b021, b012, b102, b201, b111;\n"
    "patch in vec3 n110, n011, n101;\n"
    "out vec3 wnormal;\n"
    "out vec3 wpos;\n"
    "void main() {\n"
    "    float u = gl_TessCoord.x, v = gl_TessCoord.y, w = gl_TessCoord.z;\n"
    "    vec3 p = tpos[0] * u * u * u + tpos[1] * v * v * v + tpos[2] * w * w * w\n"
    "           + 3.0 * (b210 * u * u * v + b120 * u * v * v + b021 * v * v * w\n"
    "                  + b012 * v * w * w + b102 * w * w * u + b201 * w * u * u)\n"
    "           + 6.0 * b111 * u * v * w;\n"
    "    vec3 n = tnormal[0] * u * u + tnormal[1] * v * v + tnormal[2] * w * w\n"
    "           + n110 * u * v + n011 * v * w + n101 * w * u;\n"
    "    wnormal = n;\n"
    "    wpos = p;\n"
    "    gl_Position = mvp * vec4(p, 1.0);\n"
    "}\n";

static const char* kPnFs =
    "in vec3 wnormal;\n"
    "in vec3 wpos;\n"
    "out vec4 color;\n"
    "void main() {\n"
    "    vec3 n = normalize(wnormal);\n"
    "    vec3 l = normalize(vec3(0.5, 0.9, 0.6));\n"
    "    vec3 v = normalize(eye.xyz - wpos);\n"
    "    vec3 h = normalize(l + v);\n"
    "    float diffuse = max(dot(n, l), 0.0);\n"
    "    float specular = pow(max(dot(n, h), 0.0), 32.0);\n"
    "    vec3 albedo = vec3(0.8, 0.35, 0.2);\n"
    "    color = vec4(albedo * (0.15 + 0.85 * diffuse) + vec3(0.5) * specular, 1.0);\n"
    "}\n";

/* ---- isolines --------------------------------------------------------- */

static const char* kIsoVs =
    "layout(location = 0) in vec2 control;\n"
    "out vec2 vcontrol;\n"
    "void main() { vcontrol = control; }\n";

static const char* kIsoTcs =
    "layout(vertices = 4) out;\n"
    "in vec2 vcontrol[];\n"
    "out vec2 tcontrol[];\n"
    "void main() {\n"
    "    tcontrol[gl_InvocationID] = vcontrol[gl_InvocationID];\n"
    "    gl_TessLevelOuter[0] = params.z;  /* lines per patch */\n"
    "    gl_TessLevelOuter[1] = params.x;  /* segments per line */\n"
    "}\n";

static const char* kIsoTes =
    "layout(isolines, equal_spacing) in;\n"
    "in vec2 tcontrol[];\n"
    "out float along;\n"
    "void main() {\n"
    "    float t = gl_TessCoord.x, s = 1.0 - t;\n"
    "    vec2 p = s * s * s * tcontrol[0] + 3.0 * s * s * t * tcontrol[1]\n"
    "           + 3.0 * s * t * t * tcontrol[2] + t * t * t * tcontrol[3];\n"
    "    p.y += 0.35 * gl_TessCoord.y * (1.0 + 0.3 * params.y);\n"
    "    along = t;\n"
    "    gl_Position = mvp * vec4(p, 0.0, 1.0);\n"
    "}\n";

static const char* kIsoFs =
    "in float along;\n"
    "out vec4 color;\n"
    "void main() { color = vec4(along, 0.6, 1.0 - along, 1.0); }\n";

#ifndef GLX_CONTEXT_MAJOR_VERSION_ARB
#define GLX_CONTEXT_MAJOR_VERSION_ARB 0x2091
#define GLX_CONTEXT_MINOR_VERSION_ARB 0x2092
#define GLX_CONTEXT_PROFILE_MASK_ARB 0x9126
#define GLX_CONTEXT_CORE_PROFILE_BIT_ARB 0x00000001
#endif
typedef GLXContext (*CreateContextAttribs)(Display*, GLXFBConfig, GLXContext, Bool, const int*);

/* A window with an OpenGL 4.5 core context through GLX. */
static Window glx_window(Display* dpy, int width, int height) {
    const int fb_attrs[] = {GLX_X_RENDERABLE,
                            True,
                            GLX_DRAWABLE_TYPE,
                            GLX_WINDOW_BIT,
                            GLX_RENDER_TYPE,
                            GLX_RGBA_BIT,
                            GLX_RED_SIZE,
                            8,
                            GLX_GREEN_SIZE,
                            8,
                            GLX_BLUE_SIZE,
                            8,
                            GLX_DEPTH_SIZE,
                            24,
                            GLX_DOUBLEBUFFER,
                            True,
                            None};
    Window win;
    GLXFBConfig* fbc =
        scene::glx_config_window(dpy, fb_attrs, width, height, "no GLX framebuffer config", win);
    CreateContextAttribs create =
        (CreateContextAttribs)glXGetProcAddressARB((const GLubyte*)"glXCreateContextAttribsARB");
    if (!create) die("no glXCreateContextAttribsARB");
    const int ctx_attrs[] = {GLX_CONTEXT_MAJOR_VERSION_ARB,
                             4,
                             GLX_CONTEXT_MINOR_VERSION_ARB,
                             5,
                             GLX_CONTEXT_PROFILE_MASK_ARB,
                             GLX_CONTEXT_CORE_PROFILE_BIT_ARB,
                             None};
    GLXContext ctx = create(dpy, fbc[0], NULL, True, ctx_attrs);
    if (!ctx || !glXMakeCurrent(dpy, win, ctx)) die("no OpenGL 4.5 core context through GLX");
    XFree(fbc);
    return win;
}

int main(int argc, char** argv) {
    scene::program_name = "tessellation";
    int glx = 0;
    if (argc > 1 && !strcmp(argv[1], "--glx")) {
        glx = 1;
        ++argv;
        --argc;
    }
    if (argc < 2) die("usage: tessellation [--glx] MODE [FRAMES] [WIDTH HEIGHT]");
    const char* mode = argv[1];
    const int frames = argc > 2 ? atoi(argv[2]) : 4;
    const int width = argc > 4 ? atoi(argv[3]) : 160, height = argc > 4 ? atoi(argv[4]) : 120;
    const int mip = !strcmp(mode, "terrain-mip");
    const int terrain = mip || !strcmp(mode, "terrain"), pn = !strcmp(mode, "pn"),
              iso = !strcmp(mode, "isolines");
    if (!terrain && !pn && !iso) die("MODE: terrain, terrain-mip, pn or isolines");

    Display* dpy = XOpenDisplay(NULL);
    if (!dpy) die("cannot open the X display");
    EGLDisplay ed = EGL_NO_DISPLAY;
    EGLSurface surf = EGL_NO_SURFACE;
    EGLContext ctx = EGL_NO_CONTEXT;
    Window win;
    if (glx) {
        win = glx_window(dpy, width, height);
    } else {
        win = XCreateSimpleWindow(dpy, DefaultRootWindow(dpy), 0, 0, (unsigned)width,
                                  (unsigned)height, 0, 0, 0);
        XMapWindow(dpy, win);
        XFlush(dpy);
        ed = eglGetDisplay((EGLNativeDisplayType)dpy);
        if (ed == EGL_NO_DISPLAY || !eglInitialize(ed, NULL, NULL)) die("eglInitialize failed");
        const EGLint attrs[] = {EGL_RED_SIZE,
                                8,
                                EGL_GREEN_SIZE,
                                8,
                                EGL_BLUE_SIZE,
                                8,
                                EGL_DEPTH_SIZE,
                                24,
                                EGL_RENDERABLE_TYPE,
                                EGL_OPENGL_BIT,
                                EGL_SURFACE_TYPE,
                                EGL_WINDOW_BIT,
                                EGL_NONE};
        EGLConfig cfg;
        EGLint n = 0;
        if (!eglChooseConfig(ed, attrs, &cfg, 1, &n) || n < 1) die("no EGL config");
        if (!eglBindAPI(EGL_OPENGL_API)) die("no desktop OpenGL through EGL");
        const EGLint ctx_attrs[] = {EGL_CONTEXT_MAJOR_VERSION,
                                    4,
                                    EGL_CONTEXT_MINOR_VERSION,
                                    5,
                                    EGL_CONTEXT_OPENGL_PROFILE_MASK,
                                    EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT,
                                    EGL_NONE};
        ctx = eglCreateContext(ed, cfg, EGL_NO_CONTEXT, ctx_attrs);
        surf = eglCreateWindowSurface(ed, cfg, (EGLNativeWindowType)win, NULL);
        if (ctx == EGL_NO_CONTEXT || surf == EGL_NO_SURFACE || !eglMakeCurrent(ed, surf, surf, ctx))
            die("no OpenGL 4.5 core context");
    }

    const char* head = "#version 450 core\n";
    GLuint prog;
    if (terrain)
        prog = program(with_block(head, kTerrainVs), with_block(head, kTerrainTcs),
                       with_block(head, mip ? kTerrainMipTes : kTerrainTes),
                       with_block(head, kTerrainFs));
    else if (pn)
        prog = program(with_block(head, kPnVs), with_block(head, kPnTcs), with_block(head, kPnTes),
                       with_block(head, kPnFs));
    else
        prog = program(with_block(head, kIsoVs), with_block(head, kIsoTcs),
                       with_block(head, kIsoTes), with_block(head, kIsoFs));
    glUseProgram(prog);
    glUniformBlockBinding(prog, glGetUniformBlockIndex(prog, "Scene"), 2);
    GLuint ubo;
    glGenBuffers(1, &ubo);
    glBindBuffer(GL_UNIFORM_BUFFER, ubo);
    glBufferData(GL_UNIFORM_BUFFER, sizeof(struct SceneBlock), NULL, GL_DYNAMIC_DRAW);
    glBindBufferBase(GL_UNIFORM_BUFFER, 2, ubo);

    GLuint vao, vbo, ibo = 0;
    glGenVertexArrays(1, &vao);
    glBindVertexArray(vao);
    glGenBuffers(1, &vbo);
    glBindBuffer(GL_ARRAY_BUFFER, vbo);
    GLsizei count = 0;
    if (terrain) {
        /* 8 x 8 patches over [-8, 8]^2, 9 x 9 shared corners, indexed. */
        GLfloat corners[81 * 2];
        for (int z = 0; z <= 8; ++z)
            for (int x = 0; x <= 8; ++x) {
                corners[(z * 9 + x) * 2 + 0] = -8.0f + 2.0f * (float)x;
                corners[(z * 9 + x) * 2 + 1] = -8.0f + 2.0f * (float)z;
            }
        GLushort idx[64 * 4];
        for (int z = 0; z < 8; ++z)
            for (int x = 0; x < 8; ++x) {
                GLushort* p = &idx[(z * 8 + x) * 4];
                p[0] = (GLushort)(z * 9 + x);
                p[1] = (GLushort)(z * 9 + x + 1);
                p[2] = (GLushort)((z + 1) * 9 + x + 1);
                p[3] = (GLushort)((z + 1) * 9 + x);
            }
        glBufferData(GL_ARRAY_BUFFER, sizeof corners, corners, GL_STATIC_DRAW);
        glVertexAttribPointer(0, 2, GL_FLOAT, GL_FALSE, 0, 0);
        glEnableVertexAttribArray(0);
        glGenBuffers(1, &ibo);
        glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, ibo);
        glBufferData(GL_ELEMENT_ARRAY_BUFFER, sizeof idx, idx, GL_STATIC_DRAW);
        count = 64 * 4;
        glPatchParameteri(GL_PATCH_VERTICES, 4);

        /* A 64 x 64 float height map: a few hills and ridges. */
        constexpr int H = 64;
        static GLfloat heights[H * H * 4];
        for (int y = 0; y < H; ++y)
            for (int x = 0; x < H; ++x) {
                const float u = (float)x / (H - 1), v = (float)y / (H - 1);
                float h = 0.5f + 0.35f * sinf(6.5f * u) * cosf(5.0f * v) +
                          0.25f * sinf(17.0f * u + 9.0f * v);
                const float dx = u - 0.3f, dy = v - 0.65f;
                h += 0.6f * expf(-(dx * dx + dy * dy) * 30.0f);
                if (mip) h += ((x ^ y) & 1) ? 0.3f : -0.3f; /* gone from level 1 on */
                GLfloat* t = &heights[(y * H + x) * 4];
                t[0] = h;
                t[1] = t[2] = 0;
                t[3] = 1;
            }
        GLuint tex;
        glGenTextures(1, &tex);
        glActiveTexture(GL_TEXTURE0);
        glBindTexture(GL_TEXTURE_2D, tex);
        glTexStorage2D(GL_TEXTURE_2D, mip ? 7 : 1, GL_RGBA32F, H, H);
        glTexSubImage2D(GL_TEXTURE_2D, 0, 0, 0, H, H, GL_RGBA, GL_FLOAT, heights);
        if (mip) glGenerateMipmap(GL_TEXTURE_2D);
        GLuint sampler;
        glGenSamplers(1, &sampler);
        glSamplerParameteri(sampler, GL_TEXTURE_MIN_FILTER,
                            mip ? GL_LINEAR_MIPMAP_LINEAR : GL_LINEAR);
        glSamplerParameteri(sampler, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
        glSamplerParameteri(sampler, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
        glSamplerParameteri(sampler, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
        glBindSampler(0, sampler);
        glUniform1i(glGetUniformLocation(prog, "heightmap"), 0);
    } else if (pn) {
        /* An octahedron, flat-indexed into 8 triangles, vertex normals
         * pointing out of the centre. */
        static const float v[6][3] = {{1, 0, 0},  {-1, 0, 0}, {0, 1, 0},
                                      {0, -1, 0}, {0, 0, 1},  {0, 0, -1}};
        static const int tri[8][3] = {{0, 2, 4}, {2, 1, 4}, {1, 3, 4}, {3, 0, 4},
                                      {2, 0, 5}, {1, 2, 5}, {3, 1, 5}, {0, 3, 5}};
        GLfloat data[8 * 3 * 6];
        for (int t = 0; t < 8; ++t)
            for (int k = 0; k < 3; ++k) {
                GLfloat* d = &data[(t * 3 + k) * 6];
                for (int i = 0; i < 3; ++i) d[i] = v[tri[t][k]][i], d[3 + i] = v[tri[t][k]][i];
            }
        glBufferData(GL_ARRAY_BUFFER, sizeof data, data, GL_STATIC_DRAW);
        glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 6 * sizeof(GLfloat), 0);
        glVertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, 6 * sizeof(GLfloat),
                              (const void*)(3 * sizeof(GLfloat)));
        glEnableVertexAttribArray(0);
        glEnableVertexAttribArray(1);
        count = 8 * 3;
        glPatchParameteri(GL_PATCH_VERTICES, 3);
    } else {
        /* Five cubic curves across the window. */
        GLfloat data[5 * 4 * 2];
        for (int c = 0; c < 5; ++c) {
            const float y = -0.9f + 0.36f * (float)c;
            const float p[8] = {-0.9f, y, -0.3f, y + 0.5f, 0.3f, y - 0.5f, 0.9f, y};
            memcpy(&data[c * 8], p, sizeof p);
        }
        glBufferData(GL_ARRAY_BUFFER, sizeof data, data, GL_STATIC_DRAW);
        glVertexAttribPointer(0, 2, GL_FLOAT, GL_FALSE, 0, 0);
        glEnableVertexAttribArray(0);
        count = 5 * 4;
        glPatchParameteri(GL_PATCH_VERTICES, 4);
    }

    glViewport(0, 0, width, height);
    glEnable(GL_DEPTH_TEST);
    glEnable(GL_CULL_FACE);
    const float aspect = (float)width / (float)height;
    for (int f = 0; f < frames; ++f) {
        glClearColor(f == 0 ? 0.2f : 0.35f, f == 0 ? 0.2f : 0.5f, f == 0 ? 0.2f : 0.7f, 1.0f);
        glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
        if (f > 0) {
            struct SceneBlock b;
            memset(&b, 0, sizeof b);
            float proj[16], view[16];
            perspective(proj, 1.0f, aspect, 0.1f, 100.0f);
            if (terrain) {
                const float eye[3] = {-2.0f + 1.2f * (float)f, 4.5f, 11.0f - 1.5f * (float)f},
                            at[3] = {0, 0.5f, 0};
                look_at(view, eye, at);
                memcpy(b.eye, eye, sizeof eye);
                b.params[0] = 40.0f;
            } else if (pn) {
                const float a = 0.4f * (float)f;
                const float eye[3] = {7.0f * sinf(a), 2.5f, 7.0f * cosf(a)}, at[3] = {0, 0, 0};
                look_at(view, eye, at);
                memcpy(b.eye, eye, sizeof eye);
                b.params[0] = 1.0f + 2.3f * (float)(f - 1) + 0.7f; /* 1.7, 4.0, 6.3, ... */
            } else {
                const float ident[16] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
                memcpy(proj, ident, sizeof ident);
                memcpy(view, ident, sizeof ident);
                b.params[0] = 6.0f + 5.0f * (float)f;
                b.params[2] = 3.0f + (float)f;
            }
            mul(b.mvp, proj, view);
            b.params[1] = (float)f;
            glBufferSubData(GL_UNIFORM_BUFFER, 0, sizeof b, &b);
            if (terrain)
                glDrawElements(GL_PATCHES, count, GL_UNSIGNED_SHORT, 0);
            else if (pn)
                glDrawArraysInstanced(GL_PATCHES, 0, count, 3);
            else
                glDrawArrays(GL_PATCHES, 0, count);
        }
        if (glx)
            glXSwapBuffers(dpy, win);
        else
            eglSwapBuffers(ed, surf);
    }
    if (glx) {
        GLXContext gc = glXGetCurrentContext();
        glXMakeCurrent(dpy, None, NULL);
        glXDestroyContext(dpy, gc);
    } else {
        eglMakeCurrent(ed, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
        eglDestroySurface(ed, surf);
        eglDestroyContext(ed, ctx);
        eglTerminate(ed);
    }
    XDestroyWindow(dpy, win);
    XCloseDisplay(dpy);
    return 0;
}
