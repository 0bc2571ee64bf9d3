/* Entry points called by their extension names: OpenGL 4.5 core on an X11
 * window through EGL (captured by traces/capture.sh under Xvfb).
 *
 *   gl_aliases [FRAMES] [WIDTH HEIGHT]
 *
 * Desktop programs call ARB and EXT names that the GL registry (gl.xml)
 * lists as aliases of core entry points, and apitrace records the names
 * called. This one sets up and draws through such names only where an alias
 * exists: glActiveTextureARB, glGenerateMipmapEXT, glBindBufferARB,
 * glBufferDataARB, glMapBufferARB, glUnmapBufferARB, glBufferSubDataARB,
 * glVertexAttribPointerARB, glEnableVertexAttribArrayARB,
 * glUseProgramObjectARB, glUniform1fARB, glBlendEquationEXT,
 * glBlendFuncSeparateEXT, glGenQueriesARB, glBeginQueryARB, glEndQueryARB,
 * glGetQueryivARB, glGetQueryObjectuivARB, glDrawArraysEXT and
 * glDrawArraysInstancedARB. A mipmapped checker quad turns each frame, and
 * three instanced translucent squares are blended over it. Frame 0 is a
 * plain grey clear (the first frame shown in a new X11 EGL window replays
 * blank; see traces/reference-notes.tsv). Nothing depends on the clock. */
#define GL_GLEXT_PROTOTYPES 1
#include <EGL/egl.h>
#include <GL/glcorearb.h>
#include <X11/Xlib.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "scene_common.hpp"

using scene::die;

template <typename F>
static F alias(const char* name) {
    F f = reinterpret_cast<F>(eglGetProcAddress(name));
    if (!f) die(name);
    return f;
}

static const char* kVs =
    "#version 450 core\n"
    "layout(location = 0) in vec2 position;\n"
    "uniform float angle;\n"
    "uniform float squares;\n"
    "out vec2 uv;\n"
    "void main() {\n"
    "    uv = position * 0.5 + 0.5;\n"
    "    float a = angle * (1.0 - squares);\n"
    "    vec2 p = vec2(cos(a) * position.x - sin(a) * position.y,\n"
    "                  sin(a) * position.x + cos(a) * position.y);\n"
    "    vec2 at = vec2(-0.5 + 0.5 * float(gl_InstanceID), 0.0);\n"
    "    gl_Position = vec4(mix(p * 0.85, at + position * 0.3, squares), 0.0, 1.0);\n"
    "}\n";

static const char* kFs =
    "#version 450 core\n"
    "layout(binding = 1) uniform sampler2D checker;\n"
    "uniform float squares;\n"
    "in vec2 uv;\n"
    "out vec4 color;\n"
    "void main() {\n"
    "    vec4 t = texture(checker, uv * 3.0);\n"
    "    color = mix(t, vec4(0.9, 0.3, 0.2, 0.45), squares);\n"
    "}\n";

int main(int argc, char** argv) {
    scene::program_name = "gl_aliases";
    const int frames = argc > 1 ? atoi(argv[1]) : 4;
    const int width = argc > 3 ? atoi(argv[2]) : 160, height = argc > 3 ? atoi(argv[3]) : 120;
    const scene::Window window = scene::egl_window(width, height, true, 4, 5, 0);

    auto ActiveTextureARB = alias<PFNGLACTIVETEXTUREPROC>("glActiveTextureARB");
    auto GenerateMipmapEXT = alias<PFNGLGENERATEMIPMAPPROC>("glGenerateMipmapEXT");
    auto BindBufferARB = alias<PFNGLBINDBUFFERPROC>("glBindBufferARB");
    auto BufferDataARB = alias<PFNGLBUFFERDATAPROC>("glBufferDataARB");
    auto BufferSubDataARB = alias<PFNGLBUFFERSUBDATAPROC>("glBufferSubDataARB");
    auto MapBufferARB = alias<PFNGLMAPBUFFERPROC>("glMapBufferARB");
    auto UnmapBufferARB = alias<PFNGLUNMAPBUFFERPROC>("glUnmapBufferARB");
    auto VertexAttribPointerARB = alias<PFNGLVERTEXATTRIBPOINTERPROC>("glVertexAttribPointerARB");
    auto EnableVertexAttribArrayARB =
        alias<PFNGLENABLEVERTEXATTRIBARRAYPROC>("glEnableVertexAttribArrayARB");
    auto UseProgramObjectARB = alias<PFNGLUSEPROGRAMPROC>("glUseProgramObjectARB");
    auto Uniform1fARB = alias<PFNGLUNIFORM1FPROC>("glUniform1fARB");
    auto BlendEquationEXT = alias<PFNGLBLENDEQUATIONPROC>("glBlendEquationEXT");
    auto BlendFuncSeparateEXT = alias<PFNGLBLENDFUNCSEPARATEPROC>("glBlendFuncSeparateEXT");
    auto GenQueriesARB = alias<PFNGLGENQUERIESPROC>("glGenQueriesARB");
    auto BeginQueryARB = alias<PFNGLBEGINQUERYPROC>("glBeginQueryARB");
    auto EndQueryARB = alias<PFNGLENDQUERYPROC>("glEndQueryARB");
    auto GetQueryivARB = alias<PFNGLGETQUERYIVPROC>("glGetQueryivARB");
    auto GetQueryObjectuivARB = alias<PFNGLGETQUERYOBJECTUIVPROC>("glGetQueryObjectuivARB");
    auto DrawArraysEXT = alias<PFNGLDRAWARRAYSPROC>("glDrawArraysEXT");
    auto DrawArraysInstancedARB = alias<PFNGLDRAWARRAYSINSTANCEDPROC>("glDrawArraysInstancedARB");

    GLuint prog = glCreateProgram();
    glAttachShader(prog, scene::shader(GL_VERTEX_SHADER, kVs));
    glAttachShader(prog, scene::shader(GL_FRAGMENT_SHADER, kFs));
    glLinkProgram(prog);
    GLint ok = 0;
    glGetProgramiv(prog, GL_LINK_STATUS, &ok);
    if (!ok) die("program did not link");
    UseProgramObjectARB(prog);
    const GLint angle = glGetUniformLocation(prog, "angle"),
                squares = glGetUniformLocation(prog, "squares");

    /* A 16 x 16 checker, mipmapped by glGenerateMipmapEXT, on unit 1. */
    GLubyte texels[16 * 16 * 4];
    for (int y = 0; y < 16; ++y)
        for (int x = 0; x < 16; ++x) {
            GLubyte* t = &texels[(y * 16 + x) * 4];
            const int on = ((x >> 1) ^ (y >> 1)) & 1;
            t[0] = on ? 240 : 30, t[1] = on ? 220 : 60, t[2] = on ? 90 : 160, t[3] = 255;
        }
    GLuint tex;
    glGenTextures(1, &tex);
    ActiveTextureARB(GL_TEXTURE1);
    glBindTexture(GL_TEXTURE_2D, tex);
    glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA8, 16, 16, 0, GL_RGBA, GL_UNSIGNED_BYTE, texels);
    GenerateMipmapEXT(GL_TEXTURE_2D);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR_MIPMAP_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    ActiveTextureARB(GL_TEXTURE0);

    /* The quad, written through a mapping and patched with glBufferSubData. */
    GLuint vao, vbo;
    glGenVertexArrays(1, &vao);
    glBindVertexArray(vao);
    glGenBuffers(1, &vbo);
    BindBufferARB(GL_ARRAY_BUFFER, vbo);
    BufferDataARB(GL_ARRAY_BUFFER, 8 * sizeof(GLfloat), NULL, GL_STATIC_DRAW);
    static const GLfloat quad[] = {-1, -1, 1, -1, -1, 1, 1, 1};
    void* map = MapBufferARB(GL_ARRAY_BUFFER, GL_WRITE_ONLY);
    if (!map) die("glMapBufferARB failed");
    memcpy(map, quad, sizeof quad);
    UnmapBufferARB(GL_ARRAY_BUFFER);
    BufferSubDataARB(GL_ARRAY_BUFFER, 6 * sizeof(GLfloat), 2 * sizeof(GLfloat), &quad[6]);
    VertexAttribPointerARB(0, 2, GL_FLOAT, GL_FALSE, 0, 0);
    EnableVertexAttribArrayARB(0);

    GLint bits = 0;
    GetQueryivARB(GL_SAMPLES_PASSED, GL_QUERY_COUNTER_BITS, &bits);
    GLuint query;
    GenQueriesARB(1, &query);
    BlendEquationEXT(GL_FUNC_ADD);
    BlendFuncSeparateEXT(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA, GL_ONE, GL_ZERO);
    glViewport(0, 0, width, height);
    for (int f = 0; f < frames; ++f) {
        glClearColor(0.2f, 0.2f, 0.2f, 1.0f);
        glClear(GL_COLOR_BUFFER_BIT);
        if (f > 0) {
            glDisable(GL_BLEND);
            Uniform1fARB(angle, 0.2f * (float)f);
            Uniform1fARB(squares, 0.0f);
            BeginQueryARB(GL_SAMPLES_PASSED, query);
            DrawArraysEXT(GL_TRIANGLE_STRIP, 0, 4);
            EndQueryARB(GL_SAMPLES_PASSED);
            GLuint samples = 0;
            GetQueryObjectuivARB(query, GL_QUERY_RESULT, &samples);
            if (bits > 0 && samples == 0) die("the quad drew no samples");
            glEnable(GL_BLEND);
            Uniform1fARB(squares, 1.0f);
            DrawArraysInstancedARB(GL_TRIANGLE_STRIP, 0, 4, 3);
        }
        eglSwapBuffers(window.display, window.surface);
    }
    scene::close_window(window);
    return 0;
}
