// The driver's core: the call dispatch (each family's handlers, by entry
// point), a call's arguments and errors, packets and GPU memory, and the
// GlDriver interface over it.

#include "driver/driver.hpp"

#include <algorithm>
#include <unordered_set>

#include "common/error.hpp"
#include "trace/parser.hpp"

namespace gpusim::driver {

namespace {

// The GL registry's aliases: each name and the entry point it behaves as.
const std::unordered_map<std::string_view, std::string_view>& gl_aliases() {
    static const std::unordered_map<std::string_view, std::string_view> m = {
#include "gl_aliases.inc"
    };
    return m;
}

// Names of calls that never change what is drawn: queries, debug markers,
// EGL bookkeeping. They are counted, not replayed.
bool harmless(const std::string& n) {
    static const std::unordered_set<std::string> names = {
        "glGetError",
        // Selection and feedback (GL 2.1 §5.2, §5.3): what they record is
        // returned to the application (the trace holds glRenderMode's
        // answers); what is drawn depends only on the render mode.
        "glSelectBuffer",
        "glFeedbackBuffer",
        "glInitNames",
        "glLoadName",
        "glPushName",
        "glPopName",
        "glPassThrough",
        "glFinish",
        "glFlush",
        "glHint",
        "glReadPixels",
        "glValidateProgram",
        "glValidateProgramPipeline",
        "glReleaseShaderCompiler",
        "glCheckFramebufferStatus",
        "glInsertEventMarkerEXT",
        "glPushGroupMarkerEXT",
        "glPopGroupMarkerEXT",
        "glPushDebugGroup",
        "glPopDebugGroup",
        "glPushDebugGroupKHR",
        "glPopDebugGroupKHR",
        "glDebugMessageControl",
        "glDebugMessageControlKHR",
        "glDebugMessageCallback",
        "glDebugMessageCallbackKHR",
        "glDebugMessageInsert",
        "glDebugMessageInsertKHR",
        "glObjectLabel",
        "glObjectLabelKHR",
        "glObjectPtrLabel",
        "glObjectPtrLabelKHR",
        "glLabelObjectEXT",
        "glDiscardFramebufferEXT",
        "glInvalidateFramebuffer",
        "glInvalidateSubFramebuffer",
        "glFenceSync",
        "glClientWaitSync",
        "glWaitSync",
        "glDeleteSync",
        "eglGetDisplay",
        "eglGetPlatformDisplay",
        "eglGetPlatformDisplayEXT",
        "eglInitialize",
        "eglTerminate",
        "eglGetConfigs",
        "eglGetConfigAttrib",
        "eglQueryString",
        "eglGetProcAddress",
        "eglGetError",
        "eglSwapInterval",
        "eglReleaseThread",
        "eglQuerySurface",
        "eglQueryContext",
        "eglGetCurrentContext",
        "eglGetCurrentDisplay",
        "eglGetCurrentSurface",
        "eglWaitClient",
        "eglWaitGL",
        "eglWaitNative",
        "eglSurfaceAttrib",
        "eglQueryAPI",
        "eglCreateSyncKHR",
        "eglDestroySyncKHR",
        "eglClientWaitSyncKHR",
        "eglCreateSync",
        "eglDestroySync",
        "eglClientWaitSync",
        "eglQueryDevicesEXT",
        "eglQueryDeviceStringEXT",
        "eglQueryDisplayAttribEXT",
        "glXGetFBConfigs",
        "glXGetFBConfigAttrib",
        "glXGetVisualFromFBConfig",
        "glXGetConfig",
        "glXGetProcAddress",
        "glXGetProcAddressARB",
        "glXQueryExtensionsString",
        "glXQueryExtension",
        "glXQueryVersion",
        "glXQueryServerString",
        "glXGetClientString",
        "glXIsDirect",
        "glXGetCurrentContext",
        "glXGetCurrentDisplay",
        "glXGetCurrentDrawable",
        "glXGetCurrentReadDrawable",
        "glXWaitGL",
        "glXWaitX",
        "glXQueryDrawable",
        "glXSwapIntervalEXT",
        "glXSwapIntervalMESA",
        "glXSwapIntervalSGI",
        "glXQueryContext",
        "glReadBuffer",
    };
    if (names.count(n)) return true;
    // glGet*/glIs* queries (but not the location queries, which are handled).
    // glGetQueryBufferObject* writes a result into a buffer object.
    if ((n.rfind("glGet", 0) == 0 || n.rfind("glIs", 0) == 0) && n != "glGetUniformLocation" &&
        n != "glGetAttribLocation" && n != "glGetUniformBlockIndex" &&
        n.rfind("glGetQueryBufferObject", 0) != 0)
        return true;
    return false;
}

}  // namespace

// ---- a call's arguments and errors -----------------------------------------

std::string GlCall::arg_name(size_t n) const {
    std::string a =
        call.sig && n < call.sig->arg_names.size() ? call.sig->arg_names[n] : std::to_string(n);
    return fmt::format("call {} {} argument '{}'", call.no, call.name(), a);
}

int64_t GlCall::i(size_t n) const {
    return call.arg(n).to_int(arg_name(n));
}
uint32_t GlCall::u(size_t n) const {
    return static_cast<uint32_t>(call.arg(n).to_int(arg_name(n)));
}
float GlCall::f(size_t n) const {
    return call.arg(n).to_float(arg_name(n));
}

std::vector<int64_t> GlCall::ints(size_t n) const {
    std::vector<int64_t> out;
    const Value& a = v(n);
    if (a.kind() == Value::Kind::Array) {
        for (const auto& e : a.elems()) out.push_back(e.to_int(arg_name(n)));
    } else if (!a.is_null()) {
        out.push_back(a.to_int(arg_name(n)));
    }
    return out;
}

std::vector<float> GlCall::floats(size_t n) const {
    std::vector<float> out;
    const Value& a = v(n);
    if (a.kind() == Value::Kind::Array) {
        for (const auto& e : a.elems()) out.push_back(e.to_float(arg_name(n)));
    } else if (!a.is_null()) {
        out.push_back(a.to_float(arg_name(n)));
    }
    return out;
}

void GlCall::bad(const std::string& why) const {
    fail("call {}: {}: {}", call.no, call.to_string(6), why);
}

void GlCall::unsupported(const std::string& why) const {
    auto& u = drv.stats.unsupported[call.name()];
    if (u.count++ == 0) {
        u.first_call = call.no;
        u.first_text = call.to_string(6);
        u.why = why;
    }
    if (!drv.opt.allow_unsupported) {
        fail(
            "call {} is not supported by the driver and could change what is drawn: {}\n  "
            "{}\n  (run with --allow-unsupported to skip such calls and count them)",
            call.no, why, call.to_string(6));
    }
}

void GlCall::gl_error(const std::string& what) const {
    ++drv.stats.gl_errors[call.name() + ": " + what];
}

Context* GlCall::ctx() const {
    auto it = drv.current.find(call.thread);
    if (it == drv.current.end() || it->second == 0) return nullptr;
    auto c = drv.contexts.find(it->second);
    return c == drv.contexts.end() ? nullptr : &c->second;
}

Context* GlCall::need_ctx() const {
    Context* c = ctx();
    if (!c) gl_error("no current context");
    return c;
}

// ---- the driver --------------------------------------------------------------

Driver::Driver(gcs::PacketSink& s, DriverOptions o) : sink(s), opt(o) {
    if (!gcs::valid_tile_shape(opt.tile))
        fail("tile shape {}x{} must be powers of two from 1 to 256", opt.tile.w, opt.tile.h);
    register_window_system();
    register_buffers();
    register_textures();
    register_framebuffers();
    register_programs();
    register_fixed_state();
    register_draws();
    register_queries();
    register_compat();
    register_immediate();
    register_pixels();
}

Driver::Dispatch Driver::handler_for(const std::string& name) const {
    std::string_view n = name;
    // An alias (glActiveTextureARB) is its entry point; aliases of aliases too.
    for (int hops = 0; hops < 4; ++hops) {
        if (auto h = handlers.find(std::string(n)); h != handlers.end())
            return {h->second, std::string(n)};
        auto a = gl_aliases().find(n);
        if (a == gl_aliases().end()) break;
        n = a->second;
    }
    // No handler: the entry point the name stands for, which may be harmless.
    return {nullptr, std::string(n)};
}

void Driver::call(const Call& c) {
    ++stats.calls;
    if (frame.calls++ == 0) frame.first_call = c.no;
    frame.last_call = c.no;
    auto it = by_sig.find(c.sig);
    if (it == by_sig.end()) it = by_sig.emplace(c.sig, handler_for(c.name())).first;
    const Dispatch& d = it->second;
    GlCall g(*this, c, d.entry);
    // A command compiled into a display list (and not also executed) does
    // nothing now.
    if (!compile_into_list(c, d.entry)) {
        if (d.handler) {
            (this->*d.handler)(g);
        } else if (!harmless(d.entry)) {
            g.unsupported(fmt::format("{} is not implemented", c.name()));
        }
    }
    if (!opt.snapshots.empty() && opt.snapshots.contains(c.no, c.name())) snapshot(g);
}

void Driver::dispatch(const Call& c) {
    auto it = by_sig.find(c.sig);
    if (it == by_sig.end()) it = by_sig.emplace(c.sig, handler_for(c.name())).first;
    const Dispatch& d = it->second;
    GlCall g(*this, c, d.entry);
    if (d.handler) {
        (this->*d.handler)(g);
    } else if (!harmless(d.entry)) {
        g.unsupported(fmt::format("{} is not implemented", c.name()));
    }
}

void Driver::snapshot(GlCall& g) {
    if (trace::CallSet::is_present(g.call.name())) {
        if (presented) emit(gcs::SnapshotPkt{g.call.no, *presented});
        return;
    }
    Context* c = g.ctx();
    const auto targets = c ? current_targets(*c) : std::nullopt;
    if (!targets || !targets->color.valid() || draw_none(*c)) {
        stats.snapshots_missed.push_back(g.call.no);
        return;
    }
    emit(gcs::SnapshotPkt{g.call.no, targets->color});
}

void Driver::emit(gcs::Packet&& p) {
    if (auto* w = std::get_if<gcs::WriteMemPkt>(&p)) {
        frame.upload_bytes[static_cast<size_t>(w->client)] += w->data.size();
        stats.upload_bytes[static_cast<size_t>(w->client)] += w->data.size();
    } else if (auto* s = std::get_if<gcs::WriteSurfacePkt>(&p)) {
        frame.upload_bytes[static_cast<size_t>(s->client)] += s->data.size();
        stats.upload_bytes[static_cast<size_t>(s->client)] += s->data.size();
    }
    sink.packet(std::move(p));
}

uint64_t Driver::alloc_transient(uint64_t bytes) {
    uint64_t a = heap.allocate(bytes);
    transient.push_back(a);
    stats.gpu_memory_peak = std::max(stats.gpu_memory_peak, heap.peak_bytes());
    return a;
}

uint64_t Driver::alloc(uint64_t bytes, uint64_t align) {
    uint64_t a = heap.allocate(bytes, align);
    stats.gpu_memory_peak = std::max(stats.gpu_memory_peak, heap.peak_bytes());
    return a;
}

gcs::SurfaceDesc Driver::new_surface(uint32_t w, uint32_t h, Format fmt, uint8_t samples) {
    gcs::SurfaceDesc s;
    s.width = w;
    s.height = h;
    s.format = fmt;
    s.tile = opt.tile;
    s.samples = samples;
    s.address = alloc(s.layout().size_bytes(), 4096);
    return s;
}

// ---- GlDriver -------------------------------------------------------------------

GlDriver::GlDriver(gcs::PacketSink& sink, DriverOptions options)
    : impl_(std::make_unique<Driver>(sink, options)) {}
GlDriver::~GlDriver() = default;

void GlDriver::call(const trace::Call& c) {
    impl_->call(c);
}

void GlDriver::finish() {
    impl_->stats.tail = impl_->frame;
    impl_->stats.gpu_memory_peak = impl_->heap.peak_bytes();
}

const DriverStats& GlDriver::stats() const {
    return impl_->stats;
}

namespace {
const Program* find_program(const std::map<uint64_t, Context>& contexts, uint32_t app) {
    for (const auto& [h, c] : contexts) {
        auto it = c.share->programs.find(app);
        if (it != c.share->programs.end()) return &it->second;
    }
    return nullptr;
}
}  // namespace

const std::vector<uint8_t>* GlDriver::uniform_storage(uint32_t app) const {
    const Program* p = find_program(impl_->contexts, app);
    return p && p->linked ? &p->linked->uniforms : nullptr;
}

const std::vector<int32_t>* GlDriver::sampler_units(uint32_t app) const {
    const Program* p = find_program(impl_->contexts, app);
    return p && p->linked ? &p->linked->sampler_units : nullptr;
}

const shader::ProgramInterface* GlDriver::program_interface(uint32_t app) const {
    const Program* p = find_program(impl_->contexts, app);
    return p && p->linked ? &p->linked->iface : nullptr;
}

std::vector<uint8_t> GlDriver::buffer_contents(uint32_t app) const {
    for (const auto& [h, c] : impl_->contexts) {
        auto it = c.share->buffers.find(app);
        if (it != c.share->buffers.end()) return it->second.mirror;
    }
    return {};
}

DriverStats replay_trace(const std::string& path, gcs::PacketSink& sink,
                         const DriverOptions& options,
                         const std::function<void(uint32_t, uint64_t)>& on_frame) {
    trace::Parser parser(path);
    GlDriver driver(sink, options);
    trace::Call call;
    size_t frames = 0;
    while (parser.next(call)) {
        try {
            driver.call(call);
        } catch (const Error& e) {
            throw Error(fmt::format("{}: {}", path, e.what()));
        }
        if (on_frame && driver.stats().frames.size() != frames) {
            frames = driver.stats().frames.size();
            on_frame(uint32_t(frames - 1), parser.compressed_offset());
        }
    }
    driver.finish();
    return driver.stats();
}

}  // namespace gpusim::driver
