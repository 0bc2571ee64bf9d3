/* Query objects: OpenGL 4.5 core on an X11 window through EGL (captured by
 * traces/capture.sh under Xvfb).
 *
 *   queries [FRAMES] [WIDTH HEIGHT]
 *
 * Each frame after the first draws, with the depth test on:
 *   - an occluder quad near the eye, counted by GL_SAMPLES_PASSED;
 *   - a quad wholly behind it, counted by GL_ANY_SAMPLES_PASSED (none pass);
 *   - a quad half behind it, counted by GL_SAMPLES_PASSED;
 *   - a fan of 24 triangles, counted by GL_PRIMITIVES_GENERATED;
 *   - a full-window quad whose fragment shader loops 48 times, and a small
 *     quad with a plain shader, each timed by GL_TIME_ELAPSED;
 * and reads a GL_TIMESTAMP counter at its start and end. Every result is
 * read back with GL_QUERY_RESULT, so the capture holds llvmpipe's values.
 * The quads move a little each frame. Frame 0 is a plain grey clear (the
 * first frame shown in a new X11 EGL window replays blank; see
 * traces/reference-notes.tsv). Nothing depends on the clock. */
#define GL_GLEXT_PROTOTYPES 1
#include <EGL/egl.h>
#include <GL/glcorearb.h>
#include <X11/Xlib.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "scene_common.hpp"

using scene::die;

static const char* kVs =
    "#version 450 core\n"
    "layout(location = 0) in vec2 position;\n"
    "uniform vec4 place;  // x, y offset, scale, depth\n"
    "void main() {\n"
    "    gl_Position = vec4(position * place.z + place.xy, place.w, 1.0);\n"
    "}\n";

static const char* kFlat =
    "#version 450 core\n"
    "uniform vec4 tint;\n"
    "out vec4 color;\n"
    "void main() { color = tint; }\n";

static const char* kHeavy =
    "#version 450 core\n"
    "uniform vec4 tint;\n"
    "out vec4 color;\n"
    "void main() {\n"
    "    vec2 p = gl_FragCoord.xy * 0.01;\n"
    "    float a = 0.0;\n"
    "    for (int i = 0; i < 48; ++i) {\n"
    "        a += sin(p.x + float(i) * 0.3) * cos(p.y - float(i) * 0.2);\n"
    "        p = p.yx * 1.01 + 0.02;\n"
    "    }\n"
    "    color = vec4(tint.rgb * (0.5 + 0.01 * a), 1.0);\n"
    "}\n";

int main(int argc, char** argv) {
    scene::program_name = "queries";
    const int frames = argc > 1 ? atoi(argv[1]) : 4;
    const int width = argc > 3 ? atoi(argv[2]) : 160, height = argc > 3 ? atoi(argv[3]) : 120;
    const scene::Window window = scene::egl_window(width, height, true, 4, 5, 24);

    const GLuint flat = scene::program(kVs, kFlat), heavy = scene::program(kVs, kHeavy);

    /* A unit quad (4 vertices, a strip) then a fan of 24 triangles round the origin. */
    GLfloat v[8 + 2 * 26];
    const GLfloat quad[] = {-1, -1, 1, -1, -1, 1, 1, 1};
    for (int i = 0; i < 8; ++i) v[i] = quad[i];
    v[8] = 0, v[9] = 0;
    for (int i = 0; i <= 24; ++i) {
        const float a = 6.2831853f * (float)i / 24.0f;
        v[10 + 2 * i] = cosf(a), v[11 + 2 * i] = sinf(a);
    }
    GLuint vao, vbo;
    glGenVertexArrays(1, &vao);
    glBindVertexArray(vao);
    glGenBuffers(1, &vbo);
    glBindBuffer(GL_ARRAY_BUFFER, vbo);
    glBufferData(GL_ARRAY_BUFFER, sizeof v, v, GL_STATIC_DRAW);
    glVertexAttribPointer(0, 2, GL_FLOAT, GL_FALSE, 0, 0);
    glEnableVertexAttribArray(0);

    enum { Occluder, Hidden, Half, Fan, Heavy, Light, Start, End, Count };
    GLuint q[Count];
    glGenQueries(Count, q);
    glViewport(0, 0, width, height);
    glDepthFunc(GL_LESS);
    auto draw = [&](GLuint prog, float x, float y, float scale, float depth, float r, float g,
                    float b) {
        glUseProgram(prog);
        glUniform4f(glGetUniformLocation(prog, "place"), x, y, scale, depth);
        glUniform4f(glGetUniformLocation(prog, "tint"), r, g, b, 1.0f);
        glDrawArrays(GL_TRIANGLE_STRIP, 0, 4);
    };
    for (int f = 0; f < frames; ++f) {
        glClearColor(0.2f, 0.2f, 0.2f, 1.0f);
        glClearDepth(1.0);
        glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
        if (f > 0) {
            const float s = 0.05f * (float)f;
            glQueryCounter(q[Start], GL_TIMESTAMP);
            glEnable(GL_DEPTH_TEST);
            glBeginQuery(GL_TIME_ELAPSED, q[Heavy]);
            draw(heavy, 0.0f, 0.0f, 1.0f, 0.9f, 0.3f, 0.5f, 0.8f);
            glEndQuery(GL_TIME_ELAPSED);
            glBeginQuery(GL_SAMPLES_PASSED, q[Occluder]);
            draw(flat, -0.2f + s, 0.0f, 0.5f, -0.5f, 0.9f, 0.8f, 0.2f);
            glEndQuery(GL_SAMPLES_PASSED);
            glBeginQuery(GL_ANY_SAMPLES_PASSED, q[Hidden]);
            draw(flat, -0.2f + s, 0.0f, 0.3f, 0.0f, 0.9f, 0.1f, 0.1f);
            glEndQuery(GL_ANY_SAMPLES_PASSED);
            glBeginQuery(GL_SAMPLES_PASSED, q[Half]);
            draw(flat, 0.3f + s, 0.3f, 0.4f, 0.0f, 0.1f, 0.9f, 0.1f);
            glEndQuery(GL_SAMPLES_PASSED);
            glBeginQuery(GL_TIME_ELAPSED, q[Light]);
            draw(flat, -0.8f, -0.8f, 0.1f, -0.9f, 1.0f, 1.0f, 1.0f);
            glEndQuery(GL_TIME_ELAPSED);
            glBeginQuery(GL_PRIMITIVES_GENERATED, q[Fan]);
            glUseProgram(flat);
            glUniform4f(glGetUniformLocation(flat, "place"), 0.6f, -0.5f, 0.3f, -0.8f);
            glUniform4f(glGetUniformLocation(flat, "tint"), 0.2f, 0.9f, 0.9f, 1.0f);
            glDrawArrays(GL_TRIANGLE_FAN, 4, 26);
            glEndQuery(GL_PRIMITIVES_GENERATED);
            glQueryCounter(q[End], GL_TIMESTAMP);
            glDisable(GL_DEPTH_TEST);
            GLuint64 r[Count];
            for (int k = 0; k < Count; ++k) glGetQueryObjectui64v(q[k], GL_QUERY_RESULT, &r[k]);
            if (r[Occluder] == 0 || r[Hidden] != 0 || r[Half] == 0 || r[Fan] != 24) {
                fprintf(stderr, "occluder %llu hidden %llu half %llu fan %llu\n",
                        (unsigned long long)r[Occluder], (unsigned long long)r[Hidden],
                        (unsigned long long)r[Half], (unsigned long long)r[Fan]);
                die("unexpected query results");
            }
        }
        eglSwapBuffers(window.display, window.surface);
    }
    scene::close_window(window);
    return 0;
}
