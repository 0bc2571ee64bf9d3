// The window system: EGL and GLX configs, surfaces, contexts, make-current and swaps.

#include "driver/driver.hpp"

#include "common/error.hpp"

namespace gpusim::driver {

void Driver::egl_bind_api(GlCall& g) {
    egl_api = g.u(0);
}

std::optional<uint8_t> Driver::asked_samples(GlCall& g, const std::vector<int64_t>& attribs,
                                             int64_t samples_attr, bool pairs_end_at_zero) {
    for (size_t k = 0; k + 1 < attribs.size(); k += 2) {
        if (pairs_end_at_zero && attribs[k] == 0) break;
        if (attribs[k] == samples_attr) {
            const auto n = supported_samples(attribs[k + 1]);
            if (!n)
                g.unsupported(fmt::format("a config of {} samples (at most {})", attribs[k + 1],
                                          gcs::kMaxSamples));
            return n;
        }
    }
    return uint8_t(1);
}

// eglChooseConfig(dpy, attribs, configs, size, num).
void Driver::egl_choose_config(GlCall& g) {
    const auto n = asked_samples(g, g.ints(1), 0x3031 /* EGL_SAMPLES */, false);
    for (int64_t h : g.ints(2)) config_samples[uint64_t(h)] = n.value_or(1);
}

// glXChooseFBConfig(dpy, screen, attribs, nitems) returns the configs;
// glXChooseVisual(dpy, screen, attribs) a visual (attribs are a list of
// names, booleans without a value, so only a multisample ask is read).
void Driver::glx_choose_config(GlCall& g) {
    const Call& c = g.call;
    const bool visual = g.entry == "glXChooseVisual";
    const auto attribs = g.ints(2);
    // GLX_ACCUM_RED_SIZE .. GLX_ACCUM_ALPHA_SIZE (14 .. 17).
    auto accum_size = [](int64_t a) { return a >= 14 && a <= 17; };
    if (visual) {
        // GLX 1.4 §3.3.2: GLX_USE_GL, GLX_RGBA, GLX_DOUBLEBUFFER and
        // GLX_STEREO stand alone; every other name is followed by its value.
        for (size_t k = 0; k < attribs.size() && attribs[k] != 0;) {
            const int64_t a = attribs[k];
            if (a == 1 || a == 4 || a == 5 || a == 6) {
                ++k;
                continue;
            }
            const int64_t v = k + 1 < attribs.size() ? attribs[k + 1] : 0;
            if (a == 100000 /* GLX_SAMPLE_BUFFERS */ && v > 0)
                return g.unsupported("multisample visuals of glXChooseVisual");
            if (accum_size(a) && v > 0)
                return g.unsupported("accumulation buffer visuals of glXChooseVisual");
            k += 2;
        }
        return;
    }
    const auto n = asked_samples(g, attribs, 100001 /* GLX_SAMPLES */, true);
    bool accum = false;
    for (size_t k = 0; k + 1 < attribs.size() && attribs[k] != 0; k += 2)
        accum = accum || (accum_size(attribs[k]) && attribs[k + 1] > 0);
    if (!c.has_ret) return;
    auto config = [&](uint64_t h) {
        config_samples[h] = n.value_or(1);
        if (accum) accum_configs.insert(h);
    };
    if (c.ret.kind() == Value::Kind::Array) {
        for (const auto& e : c.ret.elems()) config(e.to_uint());
    } else if (!c.ret.is_null()) {
        config(c.ret.to_uint());
    }
}

uint8_t Driver::samples_of_config(uint64_t config) const {
    auto it = config_samples.find(config);
    return it == config_samples.end() ? 1 : it->second;
}

void Driver::egl_create_window_surface(GlCall& g) {
    const Call& c = g.call;
    if (!c.has_ret || c.ret.to_int() == 0) return;
    Surface s;
    s.handle = c.ret.to_uint();
    s.serial = next_surface_serial++;
    s.samples = samples_of_config(g.v(1).to_uint());
    // EGL_KHR_gl_colorspace: EGL_GL_COLORSPACE_KHR = EGL_GL_COLORSPACE_SRGB_KHR.
    auto attribs = g.ints(3);
    for (size_t k = 0; k + 1 < attribs.size(); k += 2)
        if (attribs[k] == 0x309D) s.srgb = attribs[k + 1] == 0x3089;
    surfaces[s.handle] = s;
}

void Driver::egl_create_pbuffer_surface(GlCall& g) {
    const Call& c = g.call;
    if (!c.has_ret || c.ret.to_int() == 0) return;
    Surface s;
    s.handle = c.ret.to_uint();
    s.serial = next_surface_serial++;
    s.samples = samples_of_config(g.v(1).to_uint());
    auto attribs = g.ints(2);
    for (size_t k = 0; k + 1 < attribs.size(); k += 2) {
        if (attribs[k] == EGL_WIDTH) s.w = static_cast<uint32_t>(attribs[k + 1]);
        if (attribs[k] == EGL_HEIGHT) s.h = static_cast<uint32_t>(attribs[k + 1]);
    }
    surfaces[s.handle] = s;
    if (s.w && s.h) size_surface(surfaces[s.handle], s.w, s.h);
}

void Driver::egl_destroy_surface(GlCall& g) {
    auto it = surfaces.find(g.u(1));
    if (it != surfaces.end()) it->second.destroyed = true;
}

void Driver::size_surface(Surface& s, uint32_t w, uint32_t h) {
    if (s.color.valid() && s.w == w && s.h == h) return;
    if (s.color.valid()) {
        heap.free(s.color.address);
        heap.free(s.depth.address);
    }
    if (s.accum_buffer.valid()) heap.free(s.accum_buffer.address);
    s.w = w;
    s.h = h;
    const Format cf = s.srgb ? Format::SRGBA8 : Format::RGBA8;
    if (s.resolved.valid()) heap.free(s.resolved.address);
    s.color = new_surface(w, h, cf, s.samples);
    s.depth = new_surface(w, h, Format::D24S8, s.samples);
    s.resolved = s.samples > 1 ? new_surface(w, h, cf) : gcs::SurfaceDesc{};
    // The accumulation buffer, as Mesa's state tracker allocates it.
    s.accum_buffer = s.accum ? new_surface(w, h, Format::RGBA16_SNORM) : gcs::SurfaceDesc{};
    if (s.accum)
        stats.render_targets[fmt::format("window surface {} accumulation", s.serial)] = {
            w, h, Format::RGBA16_SNORM};
    stats.render_targets[fmt::format("window surface {} colour", s.serial)] = {w, h, cf};
    stats.render_targets[fmt::format("window surface {} depth/stencil", s.serial)] = {
        w, h, Format::D24S8};
    rts.reset();
}

void Driver::egl_create_context(GlCall& g) {
    const Call& c = g.call;
    if (!c.has_ret || c.ret.to_int() == 0) return;
    Context ctx;
    ctx.handle = c.ret.to_uint();
    uint64_t share = g.v(2).to_uint();
    auto sh = contexts.find(share);
    ctx.share = sh != contexts.end() ? sh->second.share : std::make_shared<ShareGroup>();
    auto attribs = g.ints(3);
    for (size_t k = 0; k + 1 < attribs.size(); k += 2) {
        if (attribs[k] == EGL_CONTEXT_CLIENT_VERSION)
            ctx.client_version = static_cast<int>(attribs[k + 1]);
    }
    if (egl_api == EGL_OPENGL_API) {
        // Desktop OpenGL: shaders without #version are GLSL 1.10.
        ctx.desktop = true;
        ctx.compat_profile =
            compatibility_profile(attribs, EGL_CONTEXT_MAJOR_VERSION, EGL_CONTEXT_MINOR_VERSION,
                                  EGL_CONTEXT_OPENGL_PROFILE_MASK);
    } else if (egl_api != EGL_OPENGL_ES_API) {
        g.unsupported(
            "only OpenGL and OpenGL ES contexts are supported (eglBindAPI chose another API)");
    }
    last_context_desktop = ctx.desktop;
    last_context_compat = ctx.compat_profile;
    last_client_version = ctx.client_version;
    contexts[ctx.handle] = std::move(ctx);
}

// Whether a desktop context's attributes ask for the compatibility profile:
// the profile mask (core by default) matters from version 3.2 on, and
// versions before it are compatibility contexts (GLX_ARB_create_context,
// EGL 1.5 §3.7.1.1).
bool Driver::compatibility_profile(const std::vector<int64_t>& attribs, int64_t major_key,
                                   int64_t minor_key, int64_t mask_key) {
    int64_t major = 1, minor = 0, mask = 1;
    for (size_t k = 0; k + 1 < attribs.size(); k += 2) {
        if (attribs[k] == major_key) major = attribs[k + 1];
        if (attribs[k] == minor_key) minor = attribs[k + 1];
        if (attribs[k] == mask_key) mask = attribs[k + 1];
    }
    return major * 10 + minor < 32 || (mask & 2) != 0;
}

// GLX: glXCreateContext(dpy, vis, share, direct),
// glXCreateNewContext(dpy, config, render_type, share, direct) and
// glXCreateContextAttribsARB(dpy, config, share, direct, attribs). All
// desktop OpenGL contexts.
void Driver::glx_create_context(GlCall& g) {
    const Call& c = g.call;
    if (!c.has_ret || c.ret.to_int() == 0) return;
    Context ctx;
    ctx.handle = c.ret.to_uint();
    ctx.desktop = true;
    // GLX_ARB_create_context: GLX_CONTEXT_MAJOR/MINOR_VERSION_ARB and
    // GLX_CONTEXT_PROFILE_MASK_ARB.
    ctx.compat_profile = g.entry != "glXCreateContextAttribsARB" ||
                         compatibility_profile(g.ints(4), 0x2091, 0x2092, 0x9126);
    if (g.entry != "glXCreateContext") {
        ctx.window_samples = samples_of_config(g.v(1).to_uint());
        ctx.window_accum = accum_configs.count(g.v(1).to_uint()) != 0;
    }
    const size_t share_arg = g.entry == "glXCreateNewContext" ? 3 : 2;
    auto sh = contexts.find(g.v(share_arg).to_uint());
    ctx.share = sh != contexts.end() ? sh->second.share : std::make_shared<ShareGroup>();
    last_context_desktop = true;
    last_context_compat = ctx.compat_profile;
    contexts[ctx.handle] = std::move(ctx);
}

// glXMakeCurrent(dpy, drawable, ctx) and glXMakeContextCurrent(dpy, draw,
// read, ctx). A drawable is an X window: its surface is made on first use
// and sized by apitrace's fake glViewport, as for EGL.
void Driver::glx_make_current(GlCall& g) {
    const Call& c = g.call;
    if (c.has_ret && c.ret.to_int() == 0) return;
    const bool ctx_current = g.entry == "glXMakeContextCurrent";
    const uint64_t draw = g.v(1).to_uint(), h = g.v(ctx_current ? 3 : 2).to_uint();
    if (draw && !surfaces.count(draw)) {
        Surface s;
        s.handle = draw;
        s.serial = next_surface_serial++;
        auto ctx = contexts.find(h);
        if (ctx != contexts.end()) {
            s.samples = ctx->second.window_samples;
            s.accum = ctx->second.window_accum;
        }
        surfaces[draw] = s;
    }
    if (h) context_on_demand(h, true);
    make_current(g, draw, h);
}

// eglDestroyContext(dpy, ctx) and glXDestroyContext(dpy, ctx).
void Driver::egl_destroy_context(GlCall& g) {
    uint64_t h = g.v(1).to_uint();
    for (auto& [t, c] : current)
        if (c == h) return;  // destroyed when released
    contexts.erase(h);
}

// A trace cut with gltrim (or apitrace trim) can use a surface, and a
// context, that it never creates (they were made before the frames kept).
// As glretrace does, such a surface is made on first use and sized by the
// glViewport apitrace recorded at make-current (glretrace_egl.cpp,
// getDrawable); a context the trace never created is made then too, of
// the kind of the last one created (glretrace makes GLX ones so; for EGL
// it leaves none current, and draws nothing).
Surface& Driver::surface_on_demand(uint64_t handle) {
    auto it = surfaces.find(handle);
    if (it != surfaces.end()) return it->second;
    Surface s;
    s.handle = handle;
    s.serial = next_surface_serial++;
    s.made_on_demand = true;
    ++stats.surfaces_made_on_demand;
    return surfaces[handle] = s;
}

void Driver::context_on_demand(uint64_t handle, bool glx) {
    if (contexts.count(handle)) return;
    Context ctx;
    ctx.handle = handle;
    ctx.desktop = glx || egl_api == EGL_OPENGL_API || last_context_desktop;
    ctx.compat_profile = ctx.desktop && last_context_compat;
    ctx.client_version = last_client_version;
    ctx.share = std::make_shared<ShareGroup>();
    ++stats.contexts_made_on_demand;
    contexts[handle] = std::move(ctx);
}

void Driver::egl_make_current(GlCall& g) {
    const Call& c = g.call;
    if (c.has_ret && c.ret.to_int() == 0) return;  // failed in the capture
    const uint64_t draw = g.v(1).to_uint(), h = g.v(3).to_uint();
    if (draw) surface_on_demand(draw);
    if (h) context_on_demand(h, false);
    make_current(g, draw, h);
}

void Driver::make_current(GlCall& g, uint64_t draw, uint64_t h) {
    const Call& c = g.call;
    uint64_t old = current[c.thread];
    current[c.thread] = h;
    if (old && old != h) {
        auto it = contexts.find(old);
        if (it != contexts.end() && it->second.destroyed) contexts.erase(it);
    }
    if (h) {
        auto it = contexts.find(h);
        if (it == contexts.end()) g.bad("eglMakeCurrent of a context the trace never created");
        it->second.draw_surface = draw;
    }
    make_current_call = c.no;
    rts.reset();
}

// eglSwapBuffers(dpy, surface) and glXSwapBuffers(dpy, drawable).
void Driver::egl_swap_buffers(GlCall& g) {
    const Call& c = g.call;
    auto it = surfaces.find(g.v(1).to_uint());
    if (it == surfaces.end())
        g.bad(
            "eglSwapBuffers of a surface no call made current and the trace never created (a "
            "trimmed trace keeps the eglMakeCurrent that precedes its frames)");
    if (!it->second.color.valid())
        g.bad(
            "eglSwapBuffers of a surface whose size is unknown (no glViewport recorded when it was "
            "made current)");
    frame.last_call = c.no;
    const Surface& s = it->second;
    if (s.samples > 1) {
        // A multisample window is resolved into what is displayed.
        gcs::CopySurfacePkt r{s.color, s.resolved, 0, 0, 0, 0, s.w, s.h};
        r.client = Client::Color;
        emit(std::move(r));
    }
    presented = s.samples > 1 ? s.resolved : s.color;
    emit(gcs::PresentPkt{c.no, frame_no, *presented});
    end_frame(g);
}

void Driver::end_frame(GlCall& g) {
    stats.frames.push_back(frame);
    frame = FrameStats{};
    frame.first_call = g.call.no + 1;
    ++frame_no;
    for (uint64_t a : transient) heap.free(a);
    transient.clear();
    for (auto& [h, c] : contexts)
        for (auto& [n, p] : c.share->programs)
            if (p.linked) p.linked->dirty = true;
    // A pipeline's program uploads its uniforms the same way.
    for (auto& [key, pp] : pipeline_programs) pp.linked->dirty = true;
    // And so do the programs with generated fixed-function stages.
    for (auto& [key, ff] : ff_programs) ff.linked->dirty = true;
}

void Driver::register_window_system() {
    auto& h = handlers;
    h["eglBindAPI"] = &Driver::egl_bind_api;
    h["eglCreateWindowSurface"] = &Driver::egl_create_window_surface;
    h["eglChooseConfig"] = &Driver::egl_choose_config;
    h["glXChooseFBConfig"] = &Driver::glx_choose_config;
    h["glXChooseVisual"] = &Driver::glx_choose_config;
    h["eglCreatePlatformWindowSurface"] = &Driver::egl_create_window_surface;
    h["eglCreatePlatformWindowSurfaceEXT"] = &Driver::egl_create_window_surface;
    h["eglCreatePbufferSurface"] = &Driver::egl_create_pbuffer_surface;
    h["eglDestroySurface"] = &Driver::egl_destroy_surface;
    h["eglCreateContext"] = &Driver::egl_create_context;
    h["eglDestroyContext"] = &Driver::egl_destroy_context;
    h["eglMakeCurrent"] = &Driver::egl_make_current;
    h["eglSwapBuffers"] = &Driver::egl_swap_buffers;
    h["glXSwapBuffers"] = &Driver::egl_swap_buffers;
    h["glXCreateContext"] = &Driver::glx_create_context;
    h["glXCreateNewContext"] = &Driver::glx_create_context;
    h["glXCreateContextAttribsARB"] = &Driver::glx_create_context;
    h["glXMakeCurrent"] = &Driver::glx_make_current;
    h["glXMakeContextCurrent"] = &Driver::glx_make_current;
    h["glXDestroyContext"] = &Driver::egl_destroy_context;
}

}  // namespace gpusim::driver
