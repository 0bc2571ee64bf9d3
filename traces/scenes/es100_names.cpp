/* GLSL ES 1.00 identifiers that later dialects reserve: OpenGL ES 2.0 on an
 * X11 window through EGL (captured by traces/capture.sh under Xvfb).
 *
 *   es100_names [FRAMES] [WIDTH HEIGHT]
 *
 * The shaders name a function parameter `sampler`, and locals, functions and
 * a uniform `texture`, `layout`, `smooth`, `uint`, `buffer`, `shared`,
 * `patch`, `sample`, `centroid`, `filter`, `subroutine` and `resource`: legal
 * in GLSL ES 1.00 (none is among its keywords or reserved words, section
 * 3.7), but keywords of the desktop or ES 3.x dialects a simulator upgrades
 * ES 1.00 source to. A textured quad turns a little each frame. Frame 0 is a
 * plain grey clear (the first frame shown in a new X11 EGL window replays
 * blank; see traces/reference-notes.tsv). Nothing depends on the clock. */
#include <EGL/egl.h>
#include <GLES2/gl2.h>
#include <X11/Xlib.h>
#include <math.h>
#include <stdlib.h>

#include "scene_common.hpp"

using scene::die;

static const char* kVs =
    "attribute vec2 position;\n"
    "uniform float layout;\n"
    "varying vec2 smooth;\n"
    "vec2 patch(vec2 p, float centroid) {\n"
    "    float c = cos(centroid), s = sin(centroid);\n"
    "    return vec2(c * p.x - s * p.y, s * p.x + c * p.y);\n"
    "}\n"
    "void main() {\n"
    "    smooth = position * 0.5 + 0.5;\n"
    "    gl_Position = vec4(patch(position * 0.8, layout), 0.0, 1.0);\n"
    "}\n";

static const char* kFs =
    "precision mediump float;\n"
    "uniform sampler2D texture;\n"
    "varying vec2 smooth;\n"
    "vec4 sample(sampler2D sampler, vec2 uint) { return texture2D(sampler, uint); }\n"
    "float filter(float buffer, float shared) { return mix(buffer, shared, 0.5); }\n"
    "void main() {\n"
    "    vec4 resource = sample(texture, smooth);\n"
    "    float subroutine = filter(resource.r, resource.g);\n"
    "    gl_FragColor = vec4(resource.rgb, 1.0) * (0.6 + 0.4 * subroutine);\n"
    "}\n";

int main(int argc, char** argv) {
    scene::program_name = "es100_names";
    const int frames = argc > 1 ? atoi(argv[1]) : 4;
    const int width = argc > 3 ? atoi(argv[2]) : 160, height = argc > 3 ? atoi(argv[3]) : 120;
    const scene::Window window = scene::egl_window(width, height, false, 2, 0, 0);

    const GLuint prog = scene::program(kVs, kFs, {{0, "position"}});
    glUseProgram(prog);
    const GLint angle = glGetUniformLocation(prog, "layout");
    glUniform1i(glGetUniformLocation(prog, "texture"), 0);

    /* An 8 x 8 checker of two colours, nearest filtered. */
    GLubyte texels[8 * 8 * 4];
    for (int y = 0; y < 8; ++y)
        for (int x = 0; x < 8; ++x) {
            GLubyte* t = &texels[(y * 8 + x) * 4];
            const int on = (x ^ y) & 1;
            t[0] = on ? 230 : 40, t[1] = on ? 180 : 90, t[2] = on ? 60 : 200, t[3] = 255;
        }
    GLuint tex;
    glGenTextures(1, &tex);
    glBindTexture(GL_TEXTURE_2D, tex);
    glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA, 8, 8, 0, GL_RGBA, GL_UNSIGNED_BYTE, texels);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);

    static const GLfloat quad[] = {-1, -1, 1, -1, -1, 1, 1, 1};
    GLuint vbo;
    glGenBuffers(1, &vbo);
    glBindBuffer(GL_ARRAY_BUFFER, vbo);
    glBufferData(GL_ARRAY_BUFFER, sizeof quad, quad, GL_STATIC_DRAW);
    glVertexAttribPointer(0, 2, GL_FLOAT, GL_FALSE, 0, 0);
    glEnableVertexAttribArray(0);
    glViewport(0, 0, width, height);
    for (int f = 0; f < frames; ++f) {
        glClearColor(f == 0 ? 0.2f : 0.1f, 0.2f, f == 0 ? 0.2f : 0.3f, 1.0f);
        glClear(GL_COLOR_BUFFER_BIT);
        if (f > 0) {
            glUniform1f(angle, 0.15f * (float)f);
            glDrawArrays(GL_TRIANGLE_STRIP, 0, 4);
        }
        eglSwapBuffers(window.display, window.surface);
    }
    scene::close_window(window);
    return 0;
}
