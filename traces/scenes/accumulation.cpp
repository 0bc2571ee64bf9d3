/* The accumulation buffer: OpenGL compatibility profile on an X11 window
 * through GLX (EGL configs have no accumulation buffer), captured by
 * traces/capture.sh --api gl under Xvfb.
 *
 *   accumulation [FRAMES] [WIDTH HEIGHT]
 *
 * What motion blur and antialiasing loops of GL 1.x programs do (GL 2.1
 * §4.2.4): each frame after the first clears the accumulation buffer to a
 * colour of its own (glClearAccum), draws a smooth-shaded fan and a quad
 * four times, moved a little each time, and adds each image at a quarter
 * weight (GL_LOAD, then GL_ACCUM); it then scales the sum (GL_MULT), biases
 * it (GL_ADD), and returns it to the window (GL_RETURN): whole at a weight
 * of 1.1 in frame 1; in frame 2 with the red channel masked off; in frame 3
 * inside a scissor box, after a scissored clear of the accumulation buffer.
 * Frame 0 is a plain grey clear (the first frame shown in a new X11 window
 * replays blank; see traces/reference-notes.tsv). Nothing depends on the
 * clock.
 *
 * glretrace makes its windows without an accumulation buffer, so a replay
 * of the capture on Mesa ignores every glAccum (GL_INVALID_OPERATION) and
 * its frames are no reference. The program itself is: with
 * ACCUMULATION_FRAMES=DIR it also writes each frame as it drew it, read back
 * before the swap, to DIR/frame_NNNN.ppm (rows top to bottom); run on
 * llvmpipe, those are the reference (traces/scenes/accumulation/live/). */
#define GL_GLEXT_PROTOTYPES 1
#include <GL/gl.h>
#include <GL/glext.h>
#include <GL/glx.h>
#include <X11/Xlib.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "scene_common.hpp"

using scene::die;

namespace {

struct GlxWindow {
    Display* dpy;
    Window win;
    GLXContext ctx;
};

// A window of an RGB888 config with a 16-bit-per-channel accumulation
// buffer, and a compatibility context on it.
GlxWindow glx_window(int width, int height) {
    GlxWindow w{};
    w.dpy = XOpenDisplay(nullptr);
    if (!w.dpy) die("cannot open the X display");
    const int attrs[] = {GLX_X_RENDERABLE,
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
                         GLX_ACCUM_RED_SIZE,
                         16,
                         GLX_ACCUM_GREEN_SIZE,
                         16,
                         GLX_ACCUM_BLUE_SIZE,
                         16,
                         GLX_ACCUM_ALPHA_SIZE,
                         16,
                         GLX_DOUBLEBUFFER,
                         True,
                         None};
    GLXFBConfig* fbc = scene::glx_config_window(w.dpy, attrs, width, height,
                                                "no GLX config with an accumulation buffer", w.win);
    w.ctx = glXCreateNewContext(w.dpy, fbc[0], GLX_RGBA_TYPE, nullptr, True);
    if (!w.ctx || !glXMakeCurrent(w.dpy, w.win, w.ctx)) die("no GLX context");
    XFree(fbc);
    return w;
}

void image(float t) {
    glPushMatrix();
    glTranslatef(80.0f + 6.0f * t, 60.0f + 2.0f * t, 0.0f);
    glRotatef(20.0f * t, 0, 0, 1);
    glBegin(GL_TRIANGLE_FAN);
    glColor3f(1.0f, 1.0f, 1.0f);
    glVertex2f(0, 0);
    for (int i = 0; i <= 8; ++i) {
        const float a = 6.2831853f * float(i) / 8.0f;
        glColor3f(0.5f + 0.5f * cosf(a), 0.5f + 0.5f * sinf(a), 0.3f);
        glVertex2f(40.0f * cosf(a), 40.0f * sinf(a));
    }
    glEnd();
    glPopMatrix();
    glColor3f(0.1f, 0.3f, 0.9f);
    glRectf(10.0f + 8.0f * t, 10.0f, 40.0f + 8.0f * t, 30.0f);
}

// The back buffer as drawn, rows top to bottom, to DIR/frame_NNNN.ppm.
void write_frame(const char* dir, int frame, int width, int height) {
    unsigned char* rgb = (unsigned char*)malloc(size_t(width) * size_t(height) * 3);
    glPixelStorei(GL_PACK_ALIGNMENT, 1);
    glReadBuffer(GL_BACK);
    glReadPixels(0, 0, width, height, GL_RGB, GL_UNSIGNED_BYTE, rgb);
    char path[4096];
    snprintf(path, sizeof path, "%s/frame_%04d.ppm", dir, frame);
    FILE* f = fopen(path, "wb");
    if (!f) die("cannot write a frame");
    fprintf(f, "P6\n%d %d\n255\n", width, height);
    for (int y = height - 1; y >= 0; --y)
        fwrite(rgb + size_t(y) * size_t(width) * 3, 3, size_t(width), f);
    fclose(f);
    free(rgb);
}

}  // namespace

int main(int argc, char** argv) {
    scene::program_name = "accumulation";
    const int frames = argc > 1 ? atoi(argv[1]) : 4;
    const int width = argc > 3 ? atoi(argv[2]) : 160, height = argc > 3 ? atoi(argv[3]) : 120;
    GlxWindow w = glx_window(width, height);
    scene::pixel_projection(width, height);
    for (int f = 0; f < frames; ++f) {
        glClearColor(0.25f, 0.25f, 0.25f, 1.0f);
        glClear(GL_COLOR_BUFFER_BIT);
        if (f > 0) {
            glClearAccum(0.05f * float(f), 0.0f, 0.1f, 1.0f);
            glClear(GL_ACCUM_BUFFER_BIT);
            for (int k = 0; k < 4; ++k) {
                glClearColor(0.0f, 0.0f, 0.0f, 1.0f);
                glClear(GL_COLOR_BUFFER_BIT);
                image(float(f) + 0.25f * float(k));
                glAccum(k == 0 && f != 1 ? GL_LOAD : GL_ACCUM, 0.25f);
            }
            glAccum(GL_MULT, 0.9f);
            glAccum(GL_ADD, 0.03f * float(f));
            if (f == 2) glColorMask(GL_FALSE, GL_TRUE, GL_TRUE, GL_TRUE);
            if (f == 3) {
                glEnable(GL_SCISSOR_TEST);
                glScissor(20, 15, 100, 80);
                glClearAccum(0.2f, 0.4f, 0.0f, 1.0f);
                glScissor(30, 20, 50, 40);
                glClear(GL_ACCUM_BUFFER_BIT);
                glScissor(20, 15, 100, 80);
            }
            glAccum(GL_RETURN, f == 1 ? 1.1f : 1.0f);
            glColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
            glDisable(GL_SCISSOR_TEST);
        }
        if (const char* dir = getenv("ACCUMULATION_FRAMES")) write_frame(dir, f, width, height);
        glXSwapBuffers(w.dpy, w.win);
    }
    glXMakeCurrent(w.dpy, None, nullptr);
    glXDestroyContext(w.dpy, w.ctx);
    XDestroyWindow(w.dpy, w.win);
    XCloseDisplay(w.dpy);
    return 0;
}
