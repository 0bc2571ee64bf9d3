/* Lines, outlines and legacy points: OpenGL compatibility profile on an X11
 * window through EGL (captured by traces/capture.sh under Xvfb).
 *
 *   wireframe [FRAMES] [WIDTH HEIGHT]
 *
 * What CAD tools and editors draw, where a line's end pixels depend on the
 * last bit of its window coordinates: glOrtho over the whole window maps
 * integer and half-integer object coordinates onto pixel centres and edges
 * through a scale (2 / width) that float arithmetic cannot hold exactly.
 * Each frame after the first draws, with immediate mode and the fixed
 * function:
 *   - polygons in glPolygonMode GL_LINE: GL_QUADS, GL_POLYGON, GL_TRIANGLES
 *     in both windings, a strip, a fan and a quad strip, some with edge flags
 *     off on some edges;
 *   - GL_LINES in sixteen directions, from pixel centres and from between
 *     them, and a smooth-shaded GL_LINE_LOOP and GL_LINE_STRIP;
 *   - lines of width 2 and 3;
 *   - legacy points of size 1, 2 and 3 at integer and half-integer places.
 * Frames 1 and 3 draw into the window itself; frame 2 draws into a
 * framebuffer object and blits it to the window, so that both of Mesa's
 * setup spaces (y flipped for the window, not for the object) are covered.
 * Each frame moves the whole drawing by a quarter pixel more. Frame 0 is a
 * plain grey clear (the first frame shown in a new X11 EGL window replays
 * blank; see traces/reference-notes.tsv). Nothing depends on the clock. */
#define GL_GLEXT_PROTOTYPES 1
#include <EGL/egl.h>
#include <GL/gl.h>
#include <GL/glext.h>
#include <X11/Xlib.h>
#include <stdlib.h>

#include "scene_common.hpp"

namespace {

// An axis-aligned 4 x 4 outline at (x, y) in `mode`, counter-clockwise or
// clockwise, with edge flag k on the edge from its vertex k (1 for all: none
// given).
void outline(GLenum mode, float x, float y, bool clockwise, unsigned flags = 0xf) {
    const float cx[4] = {x, x + 4, x + 4, x}, cy[4] = {y, y, y + 4, y + 4};
    glBegin(mode);
    for (int k = 0; k < 4; ++k) {
        const int i = clockwise ? (4 - k) % 4 : k;
        if (flags != 0xf) glEdgeFlag((flags >> k) & 1 ? GL_TRUE : GL_FALSE);
        glVertex2f(cx[i], cy[i]);
    }
    glEnd();
    glEdgeFlag(GL_TRUE);
}

void triangle(float x, float y, bool clockwise) {
    glBegin(GL_TRIANGLES);
    glVertex2f(x, y);
    if (clockwise) {
        glVertex2f(x + 4, y + 4);
        glVertex2f(x + 4, y);
    } else {
        glVertex2f(x + 4, y);
        glVertex2f(x + 4, y + 4);
    }
    glEnd();
}

void draw(float shift) {
    glPushMatrix();
    glTranslatef(shift, shift, 0);
    glClear(GL_COLOR_BUFFER_BIT);

    // Outlines, on pixel centres (x.5) and on integers.
    glPolygonMode(GL_FRONT_AND_BACK, GL_LINE);
    glColor3f(0.2f, 1.0f, 0.3f);
    for (int row = 0; row < 2; ++row) {
        const float y = 2.5f + 8.0f * float(row), o = row ? -0.5f : 0.0f;
        outline(GL_QUADS, 1.5f + o, y, false);
        outline(GL_QUADS, 9.5f + o, y, true);
        outline(GL_POLYGON, 17.5f + o, y, false);
        outline(GL_POLYGON, 25.5f + o, y, true);
        triangle(33.5f + o, y, false);
        triangle(41.5f + o, y, true);
        outline(GL_QUADS, 49.5f + o, y, false, 0x5);
        outline(GL_QUADS, 57.5f + o, y, false, 0xa);
        outline(GL_POLYGON, 65.5f + o, y, false, 0x5);
        outline(GL_POLYGON, 73.5f + o, y, false, 0x6);
    }
    glBegin(GL_TRIANGLE_STRIP);
    glVertex2f(81.5f, 2.5f), glVertex2f(85.5f, 2.5f), glVertex2f(81.5f, 6.5f),
        glVertex2f(85.5f, 6.5f);
    glEnd();
    glBegin(GL_TRIANGLE_FAN);
    glVertex2f(89.5f, 2.5f), glVertex2f(93.5f, 2.5f), glVertex2f(93.5f, 6.5f),
        glVertex2f(89.5f, 6.5f);
    glEnd();
    glBegin(GL_QUAD_STRIP);
    glVertex2f(97.5f, 2.5f), glVertex2f(101.5f, 2.5f), glVertex2f(97.5f, 6.5f),
        glVertex2f(101.5f, 6.5f), glVertex2f(97.5f, 10.5f), glVertex2f(101.5f, 10.5f);
    glEnd();
    glPolygonMode(GL_FRONT_AND_BACK, GL_FILL);

    // Sixteen directions, from a centre and from between centres.
    static const float dir[16][2] = {{6, 0}, {-6, 0},  {0, 6},  {0, -6}, {5, 3},  {-5, -3},
                                     {3, 5}, {-3, -5}, {5, -3}, {-5, 3}, {3, -5}, {-3, 5},
                                     {4, 4}, {-4, -4}, {4, -4}, {-4, 4}};
    glBegin(GL_LINES);
    for (int i = 0; i < 16; ++i) {
        const float x = 8.5f + 9.0f * float(i);
        glColor3f(1.0f, 0.9f, 0.2f);
        glVertex2f(x, 30.5f);
        glColor3f(0.2f, 0.4f, 1.0f);
        glVertex2f(x + dir[i][0], 30.5f + dir[i][1]);
        glColor3f(1.0f, 0.5f, 0.1f);
        glVertex2f(x + 0.25f, 46.0f);
        glVertex2f(x + 0.25f + dir[i][0] * 0.9f, 46.0f + dir[i][1] * 0.9f);
    }
    glEnd();

    // Smooth-shaded loop and strip.
    glBegin(GL_LINE_LOOP);
    for (int i = 0; i < 7; ++i) {
        glColor3f(float(i) / 6.0f, 1.0f - float(i) / 6.0f, 0.5f);
        glVertex2f(20.5f + 14.0f * float(i % 3), 60.5f + 9.0f * float(i / 3) + float(i % 2));
    }
    glEnd();
    glBegin(GL_LINE_STRIP);
    for (int i = 0; i < 9; ++i) {
        glColor3f(0.3f, float(i) / 8.0f, 1.0f - float(i) / 8.0f);
        glVertex2f(70.0f + 9.0f * float(i), 62.0f + (i % 2 ? 11.0f : 0.0f));
    }
    glEnd();

    // Wide lines.
    glColor3f(0.9f, 0.9f, 0.9f);
    for (int w = 2; w <= 3; ++w) {
        glLineWidth(float(w));
        glBegin(GL_LINES);
        const float y = 84.5f + 8.0f * float(w - 2);
        glVertex2f(6.5f, y), glVertex2f(40.5f, y + 3.0f);
        glVertex2f(50.0f, y), glVertex2f(54.0f, y + 7.0f);
        glVertex2f(70.5f, y + 6.0f), glVertex2f(100.5f, y);
        glEnd();
    }
    glLineWidth(1.0f);

    // Legacy points.
    for (int s = 1; s <= 3; ++s) {
        glPointSize(float(s));
        glBegin(GL_POINTS);
        for (int i = 0; i < 12; ++i) {
            glColor3f(1.0f, float(i) / 11.0f, float(s) / 3.0f);
            glVertex2f(110.0f + 4.0f * float(i % 6) + (i >= 6 ? 0.5f : 0.0f),
                       80.0f + 8.0f * float(s) + (i >= 6 ? 0.5f : 0.0f));
        }
        glEnd();
    }
    glPointSize(1.0f);
    glPopMatrix();
}

}  // namespace

int main(int argc, char** argv) {
    scene::program_name = "wireframe";
    const int frames = argc > 1 ? atoi(argv[1]) : 4;
    const int width = argc > 3 ? atoi(argv[2]) : 160, height = argc > 3 ? atoi(argv[3]) : 120;
    const scene::Window window = scene::egl_window(width, height, true, 2, 1, 0, nullptr, true);

    GLuint fbo, rb;
    glGenFramebuffers(1, &fbo);
    glGenRenderbuffers(1, &rb);
    glBindRenderbuffer(GL_RENDERBUFFER, rb);
    glRenderbufferStorage(GL_RENDERBUFFER, GL_RGBA8, width, height);
    glBindFramebuffer(GL_FRAMEBUFFER, fbo);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, rb);
    if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
        scene::die("the framebuffer object is incomplete");
    glBindFramebuffer(GL_FRAMEBUFFER, 0);

    scene::pixel_projection(width, height);
    for (int f = 0; f < frames; ++f) {
        glClearColor(0.25f, 0.25f, 0.25f, 1.0f);
        if (f == 0) {
            glClear(GL_COLOR_BUFFER_BIT);
        } else if (f % 2 == 0) {
            glBindFramebuffer(GL_FRAMEBUFFER, fbo);
            glClearColor(0.0f, 0.0f, 0.1f, 1.0f);
            draw(0.25f * float(f - 1));
            glBindFramebuffer(GL_READ_FRAMEBUFFER, fbo);
            glBindFramebuffer(GL_DRAW_FRAMEBUFFER, 0);
            glBlitFramebuffer(0, 0, width, height, 0, 0, width, height, GL_COLOR_BUFFER_BIT,
                              GL_NEAREST);
            glBindFramebuffer(GL_FRAMEBUFFER, 0);
        } else {
            glClearColor(0.0f, 0.0f, 0.0f, 1.0f);
            draw(0.25f * float(f - 1));
        }
        eglSwapBuffers(window.display, window.surface);
    }
    scene::close_window(window);
    return 0;
}
