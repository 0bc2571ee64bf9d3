#include "driver/gl_driver.hpp"

#include <EGL/egl.h>
#include <GLES2/gl2.h>
#include <GLES2/gl2ext.h>
#include <GLES3/gl32.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <optional>
#include <unordered_map>
#include <unordered_set>

#include "common/error.hpp"
#include "driver/gpu_heap.hpp"
#include "driver/texel_convert.hpp"
#include "gcs/registers.hpp"
#include "isa/isa.hpp"
#include "trace/parser.hpp"

namespace gpusim::driver {

using gcs::Client;
using gcs::Format;
using trace::Call;
using trace::Value;

namespace {

constexpr uint32_t kMaxTextureUnits = 32;
constexpr uint32_t kMaxUniformBufferBindings =
    36;  // GL_MAX_UNIFORM_BUFFER_BINDINGS of GL 4.5 is at least 72; ES 3.2 36
constexpr uint32_t kNoName = 0;

uint64_t primitives_for(uint32_t mode, uint64_t n) {
    switch (mode) {
        case GL_POINTS:
            return n;
        case GL_LINES:
            return n / 2;
        case GL_LINE_STRIP:
            return n >= 2 ? n - 1 : 0;
        case GL_LINE_LOOP:
            return n >= 2 ? n : 0;
        case GL_TRIANGLES:
            return n / 3;
        case GL_TRIANGLE_STRIP:
        case GL_TRIANGLE_FAN:
            return n >= 3 ? n - 2 : 0;
        default:
            return 0;
    }
}

uint32_t gl_type_bytes(uint32_t type) {
    switch (type) {
        case GL_BYTE:
        case GL_UNSIGNED_BYTE:
            return 1;
        case GL_SHORT:
        case GL_UNSIGNED_SHORT:
        case GL_HALF_FLOAT:
        case GL_HALF_FLOAT_OES:
            return 2;
        case GL_INT:
        case GL_UNSIGNED_INT:
        case GL_FLOAT:
        case GL_FIXED:
        case GL_INT_2_10_10_10_REV:
        case GL_UNSIGNED_INT_2_10_10_10_REV:
            return 4;
        default:
            return 0;
    }
}

bool is_mipmap_filter(uint32_t f) {
    return f == GL_NEAREST_MIPMAP_NEAREST || f == GL_NEAREST_MIPMAP_LINEAR ||
           f == GL_LINEAR_MIPMAP_NEAREST || f == GL_LINEAR_MIPMAP_LINEAR;
}

// Names of calls that never change what is drawn: queries, debug markers,
// EGL bookkeeping. They are counted, not replayed.
bool harmless(const std::string& n) {
    static const std::unordered_set<std::string> names = {
        "glGetError",
        "glFinish",
        "glFlush",
        "glHint",
        "glReadPixels",
        "glValidateProgram",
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
    if ((n.rfind("glGet", 0) == 0 || n.rfind("glIs", 0) == 0) && n != "glGetUniformLocation" &&
        n != "glGetAttribLocation" && n != "glGetUniformBlockIndex")
        return true;
    return false;
}

struct Buffer {
    uint64_t address = 0;
    uint64_t size = 0;
    std::vector<uint8_t> mirror;  // what GPU memory holds, for tests and map-reads
    // An active mapping: the application's pointer and the mapped range.
    uint64_t map_pointer = 0, map_offset = 0, map_length = 0;
};

struct TexLevel {
    bool defined = false;
    uint32_t w = 0, h = 0;
    Format format = Format::None;
    uint64_t address = 0;
    uint8_t samples = 1;  // a GL_TEXTURE_2D_MULTISAMPLE texture's one level
};

struct Texture {
    uint32_t target = 0;  // GL_TEXTURE_2D or GL_TEXTURE_CUBE_MAP, 0 before first bind
    std::array<std::array<TexLevel, gcs::kMaxFaces>, gcs::kMaxLevels> levels;
    uint32_t min_filter = GL_NEAREST_MIPMAP_LINEAR, mag_filter = GL_LINEAR;
    uint32_t wrap_s = GL_REPEAT, wrap_t = GL_REPEAT, wrap_r = GL_REPEAT;
    float max_anisotropy = 1.0f;
    float min_lod = -1000.0f, max_lod = 1000.0f;
    uint32_t base_level = 0, max_level = 1000;
    uint32_t compare_mode = GL_NONE, compare_func = GL_LEQUAL;
};

struct Renderbuffer {
    uint32_t w = 0, h = 0;
    Format format = Format::None;
    uint64_t address = 0;
    uint8_t samples = 1;
};

struct Shader {
    uint32_t type = 0;
    std::string source;
    std::string compiled;  // the source at the last glCompileShader
    bool was_compiled = false;
    bool delete_pending = false;
    uint32_t attached = 0;
};

struct Linked {
    uint32_t gpu_id = 0;
    shader::ProgramInterface iface;
    std::vector<uint8_t> uniforms;
    std::vector<int32_t> sampler_units;
    bool dirty = true;
    uint64_t uniform_address = 0;
    // Trace (application) uniform location -> ours (-1: inactive here).
    std::unordered_map<int64_t, int64_t> locations;
    // Per named uniform block (our index): its binding point.
    std::vector<uint32_t> block_bindings;
    // Trace block index (glGetUniformBlockIndex's answer) -> ours.
    std::unordered_map<int64_t, uint32_t> block_indices;
    bool tessellated = false;  // has tessellation control and evaluation shaders
};

struct Program {
    std::vector<uint32_t> attached;
    std::map<std::string, uint32_t> attrib_bindings;
    std::map<std::string, uint32_t> frag_data_bindings;  // glBindFragDataLocation
    std::shared_ptr<Linked> linked;
    bool delete_pending = false;
};

struct Attachment {
    enum Kind { None, Tex, Rb } kind = None;
    uint32_t name = 0, level = 0, face = 0;
};

struct Framebuffer {
    Attachment color, depth, stencil;
    std::array<Attachment, gcs::kMaxColorTargets - 1> color_more{};  // GL_COLOR_ATTACHMENT1 .. 3
    // Draw buffers (framebuffer state, GL 4.6 §17.4.1): output 0 to
    // attachment 0 unless GL_NONE; outputs 1 .. 3 to their own attachments
    // when glDrawBuffers names them.
    bool draw_none = false;
    std::array<bool, gcs::kMaxColorTargets - 1> draw_more{};
};

// A sampler object (GL 4.6 §8.2): when bound to a unit, its state replaces
// the sampling state of the texture bound there.
struct Sampler {
    uint32_t min_filter = GL_NEAREST_MIPMAP_LINEAR, mag_filter = GL_LINEAR;
    uint32_t wrap_s = GL_REPEAT, wrap_t = GL_REPEAT, wrap_r = GL_REPEAT;
    float max_anisotropy = 1.0f;
    float min_lod = -1000.0f, max_lod = 1000.0f;
    uint32_t compare_mode = GL_NONE, compare_func = GL_LEQUAL;
};

struct ShareGroup {
    std::map<uint32_t, Sampler> samplers;
    std::map<uint32_t, Buffer> buffers;
    std::map<uint32_t, Texture> textures;
    std::map<uint32_t, Renderbuffer> renderbuffers;
    std::map<uint32_t, Shader> shaders;
    std::map<uint32_t, Program> programs;
};

struct VertexAttrib {
    bool enabled = false;
    uint32_t size = 4, type = GL_FLOAT;
    bool normalized = false, integer = false;
    uint32_t stride = 0;
    uint64_t offset = 0;
    uint32_t buffer = 0;
    bool client = false;  // `data` holds the user-memory bytes apitrace captured
    std::shared_ptr<std::string> data;
    std::array<uint32_t, 4> current{0, 0, 0, gcs::f32_bits(1.0f)};
    uint32_t divisor = 0;
};

struct Surface {
    uint64_t handle = 0;
    uint32_t w = 0, h = 0;
    bool srgb = false;    // EGL_GL_COLORSPACE_SRGB: the colour buffer stores sRGB
    uint8_t samples = 1;  // a multisample config's (EGL_SAMPLES, GLX_SAMPLES)
    gcs::SurfaceDesc color, depth;
    gcs::SurfaceDesc resolved;  // multisampled: what is displayed, resolved at each swap
    bool destroyed = false;
    uint32_t serial = 0;
};

struct FixedState {
    int32_t vp_x = 0, vp_y = 0, vp_w = 0, vp_h = 0;
    float depth_near = 0.0f, depth_far = 1.0f;
    bool scissor = false;
    int32_t sc_x = 0, sc_y = 0, sc_w = 0, sc_h = 0;
    bool cull = false;
    uint32_t cull_face = GL_BACK, front_face = GL_CCW;
    bool poly_offset = false;
    float po_factor = 0, po_units = 0;
    float line_width = 1.0f;
    bool depth_test = false;
    uint32_t depth_func = GL_LESS;
    bool depth_mask = true;
    bool stencil_test = false;
    struct StencilFace {
        uint32_t func = GL_ALWAYS, ref = 0, value_mask = ~0u, write_mask = ~0u;
        uint32_t fail = GL_KEEP, zfail = GL_KEEP, zpass = GL_KEEP;
    } front, back;
    bool blend = false;
    uint32_t src_rgb = GL_ONE, dst_rgb = GL_ZERO, src_a = GL_ONE, dst_a = GL_ZERO;
    uint32_t eq_rgb = GL_FUNC_ADD, eq_a = GL_FUNC_ADD;
    std::array<float, 4> blend_color{0, 0, 0, 0};
    uint32_t color_mask = 0xf;
    bool dither = true;
    bool alpha_to_coverage = false, sample_coverage = false, sample_coverage_invert = false;
    bool multisample = true;  // GL_MULTISAMPLE (desktop GL; on by default)
    float sample_coverage_value = 1.0f;
    bool rasterizer_discard = false, primitive_restart = false;
    bool clip_zero_to_one = false;  // glClipControl(GL_LOWER_LEFT, GL_ZERO_TO_ONE)
    bool framebuffer_srgb = false;  // glEnable(GL_FRAMEBUFFER_SRGB)
    std::array<float, 4> clear_color{0, 0, 0, 0};
    float clear_depth = 1.0f;
    int32_t clear_stencil = 0;
};

// A vertex array object's state (GL 4.6 §10.3.1): the attribute arrays and
// the element buffer binding.
struct VertexArrayState {
    std::array<VertexAttrib, gcs::kMaxAttribs> attribs;
    uint32_t element_buffer = 0;
};

struct UniformBinding {
    uint32_t buffer = 0;
    uint64_t offset = 0, size = 0;  // size 0: the whole buffer (glBindBufferBase)
};

struct Context {
    uint64_t handle = 0;
    uint8_t window_samples = 1;  // GLX: the samples of its config's windows
    std::shared_ptr<ShareGroup> share;
    std::map<uint32_t, Framebuffer> framebuffers;
    FixedState st;
    uint32_t array_buffer = 0, element_buffer = 0;
    uint32_t renderbuffer = 0, framebuffer = 0;  // framebuffer: the draw framebuffer
    uint32_t read_framebuffer = 0;
    uint32_t program = 0;
    uint32_t active_texture = 0;
    std::array<std::array<uint32_t, 3>, kMaxTextureUnits>
        tex{};  // [unit][0: 2D, 1: cube, 2: 2D multisample]
    Texture default_2d, default_cube, default_2d_ms;
    std::array<VertexAttrib, gcs::kMaxAttribs> attribs;
    uint32_t unpack_alignment = 4;
    uint64_t draw_surface = 0;
    bool destroyed = false;
    int client_version = 2;
    bool desktop = false;  // an OpenGL (not ES) context
    // Vertex array objects: `attribs` and `element_buffer` above are the
    // bound one's state; the others rest here (0 is the default object).
    std::map<uint32_t, VertexArrayState> vertex_arrays;
    uint32_t vertex_array = 0;
    uint32_t uniform_buffer = 0;  // the generic GL_UNIFORM_BUFFER binding
    std::array<UniformBinding, kMaxUniformBufferBindings> uniform_bindings{};
    std::array<uint32_t, kMaxTextureUnits> sampler_objects{};
    uint32_t patch_vertices = 3;
    bool default_draw_none = false;  // the default framebuffer's glDrawBuffer(GL_NONE)
};

}  // namespace

struct GlDriver::Impl {
    gcs::PacketSink& sink;
    DriverOptions opt;
    DriverStats stats;
    GpuHeap heap;
    FrameStats frame;
    uint32_t frame_no = 0;

    std::map<uint64_t, Context> contexts;
    std::map<uint64_t, Surface> surfaces;
    std::map<uint64_t, uint64_t> current;  // thread -> context handle
    uint64_t make_current_call = UINT64_MAX;
    uint32_t egl_api = EGL_OPENGL_ES_API;
    uint32_t next_gpu_program = 0;
    uint32_t next_surface_serial = 0;

    gcs::RegisterFile regs = gcs::default_registers();
    std::vector<gcs::TextureDesc> slot_desc;
    std::vector<bool> slot_valid;
    std::optional<gcs::RenderTargetsPkt> rts;
    gcs::MoreColorTargetsPkt more_rts{};  // last sent
    std::vector<uint64_t> transient;      // freed at the end of the frame

    const Call* cur = nullptr;  // the call being replayed

    using Handler = void (Impl::*)(const Call&);
    std::unordered_map<std::string, Handler> handlers;
    std::unordered_map<const trace::FunctionSig*, Handler> by_sig;

    Impl(gcs::PacketSink& s, DriverOptions o) : sink(s), opt(o) {
        if (!gcs::valid_tile_shape(opt.tile))
            fail("tile shape {}x{} must be powers of two from 1 to 256", opt.tile.w, opt.tile.h);
        register_handlers();
    }

    // ---- errors and bookkeeping ----------------------------------------

    [[noreturn]] void bad(const std::string& why) {
        fail("call {}: {}: {}", cur->no, cur->to_string(6), why);
    }

    void unsupported(const std::string& why) {
        auto& u = stats.unsupported[cur->name()];
        if (u.count++ == 0) {
            u.first_call = cur->no;
            u.first_text = cur->to_string(6);
            u.why = why;
        }
        if (!opt.allow_unsupported) {
            fail(
                "call {} is not supported by the driver and could change what is drawn: {}\n  "
                "{}\n  (run with --allow-unsupported to skip such calls and count them)",
                cur->no, why, cur->to_string(6));
        }
    }

    void gl_error(const std::string& what) { ++stats.gl_errors[cur->name() + ": " + what]; }

    void emit(gcs::Packet&& p) {
        if (auto* w = std::get_if<gcs::WriteMemPkt>(&p)) {
            frame.upload_bytes[static_cast<size_t>(w->client)] += w->data.size();
            stats.upload_bytes[static_cast<size_t>(w->client)] += w->data.size();
        } else if (auto* s = std::get_if<gcs::WriteSurfacePkt>(&p)) {
            frame.upload_bytes[static_cast<size_t>(s->client)] += s->data.size();
            stats.upload_bytes[static_cast<size_t>(s->client)] += s->data.size();
        }
        sink.packet(std::move(p));
    }

    Context* ctx() {
        auto it = current.find(cur->thread);
        if (it == current.end() || it->second == 0) return nullptr;
        auto c = contexts.find(it->second);
        return c == contexts.end() ? nullptr : &c->second;
    }

    // The current context, or nullptr after counting a "no context" error.
    Context* need_ctx() {
        Context* c = ctx();
        if (!c) gl_error("no current context");
        return c;
    }

    // ---- argument access -----------------------------------------------

    int64_t i(size_t n) { return cur->arg(n).to_int(arg_name(n)); }
    uint32_t u(size_t n) { return static_cast<uint32_t>(cur->arg(n).to_int(arg_name(n))); }
    float f(size_t n) { return cur->arg(n).to_float(arg_name(n)); }
    const Value& v(size_t n) { return cur->arg(n); }
    std::string arg_name(size_t n) {
        std::string a =
            cur->sig && n < cur->sig->arg_names.size() ? cur->sig->arg_names[n] : std::to_string(n);
        return fmt::format("call {} {} argument '{}'", cur->no, cur->name(), a);
    }
    // Output arrays (glGen*) and input arrays are arrays; a single element may
    // be recorded as a scalar.
    std::vector<int64_t> ints(size_t n) {
        std::vector<int64_t> out;
        const Value& a = v(n);
        if (a.kind() == Value::Kind::Array) {
            for (const auto& e : a.elems()) out.push_back(e.to_int(arg_name(n)));
        } else if (!a.is_null()) {
            out.push_back(a.to_int(arg_name(n)));
        }
        return out;
    }
    std::vector<float> floats(size_t n) {
        std::vector<float> out;
        const Value& a = v(n);
        if (a.kind() == Value::Kind::Array) {
            for (const auto& e : a.elems()) out.push_back(e.to_float(arg_name(n)));
        } else if (!a.is_null()) {
            out.push_back(a.to_float(arg_name(n)));
        }
        return out;
    }

    // ---- memory --------------------------------------------------------

    uint64_t alloc_transient(uint64_t bytes) {
        uint64_t a = heap.allocate(bytes);
        transient.push_back(a);
        stats.gpu_memory_peak = std::max(stats.gpu_memory_peak, heap.peak_bytes());
        return a;
    }
    uint64_t alloc(uint64_t bytes, uint64_t align = 256) {
        uint64_t a = heap.allocate(bytes, align);
        stats.gpu_memory_peak = std::max(stats.gpu_memory_peak, heap.peak_bytes());
        return a;
    }

    gcs::SurfaceDesc new_surface(uint32_t w, uint32_t h, Format fmt, uint8_t samples = 1) {
        gcs::SurfaceDesc s;
        s.width = w;
        s.height = h;
        s.format = fmt;
        s.tile = opt.tile;
        s.samples = samples;
        s.address = alloc(s.layout().size_bytes(), 4096);
        return s;
    }

    // ---- EGL -----------------------------------------------------------

    void egl_bind_api(const Call&) { egl_api = u(0); }

    // Multisample configs: EGL_SAMPLES (EGL 1.5 §3.4) or GLX_SAMPLES asked
    // of eglChooseConfig / glXChooseFBConfig, by the configs they returned.
    // Mesa orders configs by fewest samples first, so the first of them has
    // the smallest supported count of at least what was asked.
    std::map<uint64_t, uint8_t> config_samples;

    std::optional<uint8_t> asked_samples(const std::vector<int64_t>& attribs, int64_t samples_attr,
                                         bool pairs_end_at_zero) {
        for (size_t k = 0; k + 1 < attribs.size(); k += 2) {
            if (pairs_end_at_zero && attribs[k] == 0) break;
            if (attribs[k] == samples_attr) {
                const auto n = supported_samples(attribs[k + 1]);
                if (!n)
                    unsupported(fmt::format("a config of {} samples (at most {})", attribs[k + 1],
                                            gcs::kMaxSamples));
                return n;
            }
        }
        return uint8_t(1);
    }

    // eglChooseConfig(dpy, attribs, configs, size, num).
    void egl_choose_config(const Call&) {
        const auto n = asked_samples(ints(1), 0x3031 /* EGL_SAMPLES */, false);
        for (int64_t h : ints(2)) config_samples[uint64_t(h)] = n.value_or(1);
    }

    // glXChooseFBConfig(dpy, screen, attribs, nitems) returns the configs;
    // glXChooseVisual(dpy, screen, attribs) a visual (attribs are a list of
    // names, booleans without a value, so only a multisample ask is read).
    void glx_choose_config(const Call& c) {
        const bool visual = c.name() == "glXChooseVisual";
        const auto attribs = ints(2);
        if (visual) {
            for (size_t k = 0; k + 1 < attribs.size(); ++k)
                if (attribs[k] == 100000 /* GLX_SAMPLE_BUFFERS */ && attribs[k + 1] > 0)
                    return unsupported("multisample visuals of glXChooseVisual");
            return;
        }
        const auto n = asked_samples(attribs, 100001 /* GLX_SAMPLES */, true);
        if (!c.has_ret) return;
        if (c.ret.kind() == Value::Kind::Array) {
            for (const auto& e : c.ret.elems()) config_samples[e.to_uint()] = n.value_or(1);
        } else if (!c.ret.is_null()) {
            config_samples[c.ret.to_uint()] = n.value_or(1);
        }
    }

    uint8_t samples_of_config(uint64_t config) const {
        auto it = config_samples.find(config);
        return it == config_samples.end() ? 1 : it->second;
    }

    void egl_create_window_surface(const Call& c) {
        if (!c.has_ret || c.ret.to_int() == 0) return;
        Surface s;
        s.handle = c.ret.to_uint();
        s.serial = next_surface_serial++;
        s.samples = samples_of_config(v(1).to_uint());
        // EGL_KHR_gl_colorspace: EGL_GL_COLORSPACE_KHR = EGL_GL_COLORSPACE_SRGB_KHR.
        auto attribs = ints(3);
        for (size_t k = 0; k + 1 < attribs.size(); k += 2)
            if (attribs[k] == 0x309D) s.srgb = attribs[k + 1] == 0x3089;
        surfaces[s.handle] = s;
    }

    void egl_create_pbuffer_surface(const Call& c) {
        if (!c.has_ret || c.ret.to_int() == 0) return;
        Surface s;
        s.handle = c.ret.to_uint();
        s.serial = next_surface_serial++;
        s.samples = samples_of_config(v(1).to_uint());
        auto attribs = ints(2);
        for (size_t k = 0; k + 1 < attribs.size(); k += 2) {
            if (attribs[k] == EGL_WIDTH) s.w = static_cast<uint32_t>(attribs[k + 1]);
            if (attribs[k] == EGL_HEIGHT) s.h = static_cast<uint32_t>(attribs[k + 1]);
        }
        surfaces[s.handle] = s;
        if (s.w && s.h) size_surface(surfaces[s.handle], s.w, s.h);
    }

    void egl_destroy_surface(const Call&) {
        auto it = surfaces.find(u(1));
        if (it != surfaces.end()) it->second.destroyed = true;
    }

    void size_surface(Surface& s, uint32_t w, uint32_t h) {
        if (s.color.valid() && s.w == w && s.h == h) return;
        if (s.color.valid()) {
            heap.free(s.color.address);
            heap.free(s.depth.address);
        }
        s.w = w;
        s.h = h;
        const Format cf = s.srgb ? Format::SRGBA8 : Format::RGBA8;
        if (s.resolved.valid()) heap.free(s.resolved.address);
        s.color = new_surface(w, h, cf, s.samples);
        s.depth = new_surface(w, h, Format::D24S8, s.samples);
        s.resolved = s.samples > 1 ? new_surface(w, h, cf) : gcs::SurfaceDesc{};
        stats.render_targets[fmt::format("window surface {} colour", s.serial)] = {w, h, cf};
        stats.render_targets[fmt::format("window surface {} depth/stencil", s.serial)] = {
            w, h, Format::D24S8};
        rts.reset();
    }

    void egl_create_context(const Call& c) {
        if (!c.has_ret || c.ret.to_int() == 0) return;
        Context ctx;
        ctx.handle = c.ret.to_uint();
        uint64_t share = v(2).to_uint();
        auto sh = contexts.find(share);
        ctx.share = sh != contexts.end() ? sh->second.share : std::make_shared<ShareGroup>();
        auto attribs = ints(3);
        for (size_t k = 0; k + 1 < attribs.size(); k += 2) {
            if (attribs[k] == EGL_CONTEXT_CLIENT_VERSION)
                ctx.client_version = static_cast<int>(attribs[k + 1]);
        }
        if (egl_api == EGL_OPENGL_API) {
            // Desktop OpenGL: shaders without #version are GLSL 1.10.
            ctx.desktop = true;
        } else if (egl_api != EGL_OPENGL_ES_API) {
            unsupported(
                "only OpenGL and OpenGL ES contexts are supported (eglBindAPI chose another API)");
        }
        contexts[ctx.handle] = std::move(ctx);
    }

    // GLX: glXCreateContext(dpy, vis, share, direct),
    // glXCreateNewContext(dpy, config, render_type, share, direct) and
    // glXCreateContextAttribsARB(dpy, config, share, direct, attribs). All
    // desktop OpenGL contexts.
    void glx_create_context(const Call& c) {
        if (!c.has_ret || c.ret.to_int() == 0) return;
        Context ctx;
        ctx.handle = c.ret.to_uint();
        ctx.desktop = true;
        if (c.name() != "glXCreateContext") ctx.window_samples = samples_of_config(v(1).to_uint());
        const size_t share_arg = c.name() == "glXCreateNewContext" ? 3 : 2;
        auto sh = contexts.find(v(share_arg).to_uint());
        ctx.share = sh != contexts.end() ? sh->second.share : std::make_shared<ShareGroup>();
        contexts[ctx.handle] = std::move(ctx);
    }

    // glXMakeCurrent(dpy, drawable, ctx) and glXMakeContextCurrent(dpy, draw,
    // read, ctx). A drawable is an X window: its surface is made on first use
    // and sized by apitrace's fake glViewport, as for EGL.
    void glx_make_current(const Call& c) {
        if (c.has_ret && c.ret.to_int() == 0) return;
        const bool ctx_current = c.name() == "glXMakeContextCurrent";
        const uint64_t draw = v(1).to_uint(), h = v(ctx_current ? 3 : 2).to_uint();
        if (draw && !surfaces.count(draw)) {
            Surface s;
            s.handle = draw;
            s.serial = next_surface_serial++;
            auto ctx = contexts.find(h);
            if (ctx != contexts.end()) s.samples = ctx->second.window_samples;
            surfaces[draw] = s;
        }
        make_current(c, draw, h);
    }

    // eglDestroyContext(dpy, ctx) and glXDestroyContext(dpy, ctx).
    void egl_destroy_context(const Call&) {
        uint64_t h = v(1).to_uint();
        for (auto& [t, c] : current)
            if (c == h) return;  // destroyed when released
        contexts.erase(h);
    }

    void egl_make_current(const Call& c) {
        if (c.has_ret && c.ret.to_int() == 0) return;  // failed in the capture
        make_current(c, v(1).to_uint(), v(3).to_uint());
    }

    void make_current(const Call& c, uint64_t draw, uint64_t h) {
        uint64_t old = current[c.thread];
        current[c.thread] = h;
        if (old && old != h) {
            auto it = contexts.find(old);
            if (it != contexts.end() && it->second.destroyed) contexts.erase(it);
        }
        if (h) {
            auto it = contexts.find(h);
            if (it == contexts.end()) bad("eglMakeCurrent of a context the trace never created");
            it->second.draw_surface = draw;
        }
        make_current_call = c.no;
        rts.reset();
    }

    // eglSwapBuffers(dpy, surface) and glXSwapBuffers(dpy, drawable).
    void egl_swap_buffers(const Call& c) {
        auto it = surfaces.find(v(1).to_uint());
        if (it == surfaces.end()) bad("eglSwapBuffers of an unknown surface");
        if (!it->second.color.valid()) bad("eglSwapBuffers of a surface whose size is unknown");
        frame.last_call = c.no;
        const Surface& s = it->second;
        if (s.samples > 1) {
            // A multisample window is resolved into what is displayed.
            gcs::CopySurfacePkt r{s.color, s.resolved, 0, 0, 0, 0, s.w, s.h};
            r.client = Client::Color;
            emit(std::move(r));
        }
        emit(gcs::PresentPkt{c.no, frame_no, s.samples > 1 ? s.resolved : s.color});
        end_frame();
    }

    void end_frame() {
        stats.frames.push_back(frame);
        frame = FrameStats{};
        frame.first_call = cur ? cur->no + 1 : 0;
        ++frame_no;
        for (uint64_t a : transient) heap.free(a);
        transient.clear();
        for (auto& [h, c] : contexts)
            for (auto& [n, p] : c.share->programs)
                if (p.linked) p.linked->dirty = true;
    }

    // ---- objects -------------------------------------------------------

    template <typename T>
    void gen(std::map<uint32_t, T>& m) {
        for (int64_t n : ints(1)) {
            if (n > 0) m.try_emplace(static_cast<uint32_t>(n));
        }
    }

    void gl_gen_buffers(const Call&) {
        if (auto* c = need_ctx()) gen(c->share->buffers);
    }
    void gl_gen_textures(const Call&) {
        if (auto* c = need_ctx()) gen(c->share->textures);
    }
    void gl_gen_renderbuffers(const Call&) {
        if (auto* c = need_ctx()) gen(c->share->renderbuffers);
    }
    void gl_gen_framebuffers(const Call&) {
        if (auto* c = need_ctx()) gen(c->framebuffers);
    }

    void gl_delete_buffers(const Call&) {
        Context* c = need_ctx();
        if (!c) return;
        for (int64_t n64 : ints(1)) {
            auto n = static_cast<uint32_t>(n64);
            auto it = c->share->buffers.find(n);
            if (n == 0 || it == c->share->buffers.end()) continue;
            if (it->second.address) heap.free(it->second.address);
            c->share->buffers.erase(it);
            if (c->array_buffer == n) c->array_buffer = 0;
            if (c->element_buffer == n) c->element_buffer = 0;
            for (auto& a : c->attribs)
                if (!a.client && a.buffer == n) a.buffer = 0;
        }
    }

    void free_texture(Texture& t) {
        for (auto& lv : t.levels)
            for (auto& fc : lv)
                if (fc.address) {
                    heap.free(fc.address);
                    fc = TexLevel{};
                }
    }

    void gl_delete_textures(const Call&) {
        Context* c = need_ctx();
        if (!c) return;
        for (int64_t n64 : ints(1)) {
            auto n = static_cast<uint32_t>(n64);
            auto it = c->share->textures.find(n);
            if (n == 0 || it == c->share->textures.end()) continue;
            free_texture(it->second);
            c->share->textures.erase(it);
            for (auto& unit : c->tex)
                for (auto& b : unit)
                    if (b == n) b = 0;
        }
    }

    void gl_delete_renderbuffers(const Call&) {
        Context* c = need_ctx();
        if (!c) return;
        for (int64_t n64 : ints(1)) {
            auto n = static_cast<uint32_t>(n64);
            auto it = c->share->renderbuffers.find(n);
            if (n == 0 || it == c->share->renderbuffers.end()) continue;
            if (it->second.address) heap.free(it->second.address);
            c->share->renderbuffers.erase(it);
            if (c->renderbuffer == n) c->renderbuffer = 0;
        }
    }

    void gl_delete_framebuffers(const Call&) {
        Context* c = need_ctx();
        if (!c) return;
        for (int64_t n64 : ints(1)) {
            auto n = static_cast<uint32_t>(n64);
            if (n == 0) continue;
            c->framebuffers.erase(n);
            if (c->framebuffer == n) c->framebuffer = 0;
            if (c->read_framebuffer == n) c->read_framebuffer = 0;
        }
        rts.reset();
    }

    Buffer* bound_buffer(Context& c, uint32_t target) {
        uint32_t n = 0;
        if (target == GL_ARRAY_BUFFER)
            n = c.array_buffer;
        else if (target == GL_ELEMENT_ARRAY_BUFFER)
            n = c.element_buffer;
        else if (target == GL_UNIFORM_BUFFER)
            n = c.uniform_buffer;
        else {
            unsupported(fmt::format("buffer target 0x{:x}", target));
            return nullptr;
        }
        if (n == 0) {
            gl_error("no buffer bound");
            return nullptr;
        }
        return &c.share->buffers[n];
    }

    static Client client_for(uint32_t target) {
        return target == GL_ELEMENT_ARRAY_BUFFER ? Client::Index
               : target == GL_UNIFORM_BUFFER     ? Client::Uniform
                                                 : Client::Vertex;
    }

    void gl_bind_buffer(const Call&) {
        Context* c = need_ctx();
        if (!c) return;
        uint32_t target = u(0), n = u(1);
        if (n) c->share->buffers.try_emplace(n);
        if (target == GL_ARRAY_BUFFER)
            c->array_buffer = n;
        else if (target == GL_ELEMENT_ARRAY_BUFFER)
            c->element_buffer = n;
        else if (target == GL_UNIFORM_BUFFER)
            c->uniform_buffer = n;
        else
            unsupported(fmt::format("buffer target 0x{:x}", target));
    }

    // glBindBufferBase(target, index, buffer) and glBindBufferRange(target,
    // index, buffer, offset, size): an indexed uniform buffer binding, and
    // the generic binding too.
    void gl_bind_buffer_range(const Call& call) {
        Context* c = need_ctx();
        if (!c) return;
        const uint32_t target = u(0), index = u(1), n = u(2);
        if (target != GL_UNIFORM_BUFFER)
            return unsupported(fmt::format("indexed buffer target 0x{:x}", target));
        if (index >= kMaxUniformBufferBindings)
            return gl_error("uniform buffer binding out of range");
        if (n) c->share->buffers.try_emplace(n);
        UniformBinding b;
        b.buffer = n;
        if (call.name() == "glBindBufferRange") {
            if (i(3) < 0 || i(4) <= 0) return gl_error("bad range");
            b.offset = uint64_t(i(3));
            b.size = uint64_t(i(4));
        }
        c->uniform_bindings[index] = b;
        c->uniform_buffer = n;
    }

    // ---- vertex array objects ------------------------------------------

    void gl_gen_vertex_arrays(const Call&) {
        if (auto* c = need_ctx())
            for (int64_t n : ints(1))
                if (n > 0) c->vertex_arrays.try_emplace(static_cast<uint32_t>(n));
    }

    void gl_bind_vertex_array(const Call&) {
        Context* c = need_ctx();
        if (!c) return;
        const uint32_t n = u(0);
        if (n && !c->vertex_arrays.count(n)) return gl_error("unknown vertex array");
        if (n == c->vertex_array) return;
        VertexArrayState& old = c->vertex_arrays[c->vertex_array];
        old.attribs = c->attribs;
        old.element_buffer = c->element_buffer;
        const VertexArrayState& now = c->vertex_arrays[n];
        c->attribs = now.attribs;
        c->element_buffer = now.element_buffer;
        c->vertex_array = n;
    }

    void gl_delete_vertex_arrays(const Call&) {
        Context* c = need_ctx();
        if (!c) return;
        for (int64_t n64 : ints(1)) {
            const auto n = static_cast<uint32_t>(n64);
            if (n == 0 || !c->vertex_arrays.count(n)) continue;
            if (c->vertex_array == n) {
                // Deleting the bound object binds the default one (§10.3.1).
                c->vertex_arrays[n].attribs = c->attribs;
                const VertexArrayState& def = c->vertex_arrays[0];
                c->attribs = def.attribs;
                c->element_buffer = def.element_buffer;
                c->vertex_array = 0;
            }
            c->vertex_arrays.erase(n);
        }
    }

    void gl_vertex_attrib_divisor(const Call&) {
        Context* c = need_ctx();
        if (!c) return;
        if (VertexAttrib* a = attrib(*c, 0)) a->divisor = u(1);
    }

    void gl_patch_parameter(const Call&) {
        Context* c = need_ctx();
        if (!c) return;
        if (u(0) != GL_PATCH_VERTICES)
            return unsupported(fmt::format("patch parameter 0x{:x}", u(0)));
        if (i(1) <= 0 || i(1) > int64_t(isa::kPatchMaxVertices))
            return gl_error("GL_PATCH_VERTICES out of range");
        c->patch_vertices = u(1);
    }

    // ---- sampler objects -----------------------------------------------

    void gl_gen_samplers(const Call&) {
        if (auto* c = need_ctx()) gen(c->share->samplers);
    }

    void gl_delete_samplers(const Call&) {
        Context* c = need_ctx();
        if (!c) return;
        for (int64_t n64 : ints(1)) {
            const auto n = static_cast<uint32_t>(n64);
            if (n == 0) continue;
            c->share->samplers.erase(n);
            for (auto& s : c->sampler_objects)
                if (s == n) s = 0;
        }
    }

    void gl_bind_sampler(const Call&) {
        Context* c = need_ctx();
        if (!c) return;
        const uint32_t unit = u(0), n = u(1);
        if (unit >= kMaxTextureUnits) return gl_error("texture unit out of range");
        if (n && !c->share->samplers.count(n)) return gl_error("unknown sampler");
        c->sampler_objects[unit] = n;
    }

    void gl_sampler_parameter(const Call&) {
        Context* c = need_ctx();
        if (!c) return;
        auto it = c->share->samplers.find(u(0));
        if (it == c->share->samplers.end()) return gl_error("unknown sampler");
        Sampler& sm = it->second;
        const uint32_t pname = u(1);
        const Value& pv = v(2);
        const Value& val =
            pv.kind() == Value::Kind::Array && !pv.elems().empty() ? pv.elems()[0] : pv;
        auto as_u = [&] { return static_cast<uint32_t>(val.to_int(arg_name(2))); };
        switch (pname) {
            case GL_TEXTURE_MIN_FILTER:
                sm.min_filter = as_u();
                break;
            case GL_TEXTURE_MAG_FILTER:
                sm.mag_filter = as_u();
                break;
            case GL_TEXTURE_WRAP_S:
                sm.wrap_s = as_u();
                break;
            case GL_TEXTURE_WRAP_T:
                sm.wrap_t = as_u();
                break;
            case GL_TEXTURE_WRAP_R:
                sm.wrap_r = as_u();
                break;
            case GL_TEXTURE_MAX_ANISOTROPY_EXT:
                sm.max_anisotropy = val.to_float();
                break;
            case GL_TEXTURE_MIN_LOD:
                sm.min_lod = val.to_float();
                break;
            case GL_TEXTURE_MAX_LOD:
                sm.max_lod = val.to_float();
                break;
            case GL_TEXTURE_COMPARE_MODE:
                sm.compare_mode = as_u();
                break;
            case GL_TEXTURE_COMPARE_FUNC:
                sm.compare_func = as_u();
                break;
            default:
                unsupported(fmt::format("sampler parameter 0x{:x}", pname));
        }
    }

    void write_buffer(Buffer& b, uint64_t offset, const uint8_t* data, uint64_t size,
                      Client client) {
        if (offset + size > b.size)
            bad(fmt::format("write of {} bytes at offset {} past the end of a {}-byte buffer", size,
                            offset, b.size));
        if (size == 0) return;
        std::memcpy(b.mirror.data() + offset, data, size);
        emit(gcs::WriteMemPkt{b.address + offset, client, std::vector<uint8_t>(data, data + size)});
    }

    void gl_buffer_data(const Call&) {
        Context* c = need_ctx();
        if (!c) return;
        uint32_t target = u(0);
        Buffer* b = bound_buffer(*c, target);
        if (!b) return;
        int64_t size = i(1);
        if (size < 0) return gl_error("negative size");
        if (b->address) heap.free(b->address);
        b->size = static_cast<uint64_t>(size);
        b->address = alloc(std::max<uint64_t>(b->size, 1));
        b->mirror.assign(b->size, 0);
        const Value& data = v(2);
        if (data.kind() == Value::Kind::Blob) {
            if (data.bytes().size() < b->size) bad("buffer data blob is smaller than the size");
            write_buffer(*b, 0, data.blob_span().data(), b->size, client_for(target));
        }
    }

    void gl_buffer_sub_data(const Call&) {
        Context* c = need_ctx();
        if (!c) return;
        uint32_t target = u(0);
        Buffer* b = bound_buffer(*c, target);
        if (!b) return;
        int64_t off = i(1), size = i(2);
        const Value& data = v(3);
        if (off < 0 || size < 0 || uint64_t(off + size) > b->size)
            return gl_error("range out of bounds");
        if (data.kind() != Value::Kind::Blob) return;
        if (data.bytes().size() < uint64_t(size)) bad("data blob is smaller than the size");
        write_buffer(*b, static_cast<uint64_t>(off), data.blob_span().data(),
                     static_cast<uint64_t>(size), client_for(target));
    }

    void gl_map_buffer(const Call& c) {
        Context* ctxp = need_ctx();
        if (!ctxp) return;
        uint32_t target = u(0);
        Buffer* b = bound_buffer(*ctxp, target);
        if (!b) return;
        b->map_pointer = c.has_ret ? c.ret.to_uint() : 0;
        if (c.name() == "glMapBufferRange" || c.name() == "glMapBufferRangeEXT") {
            b->map_offset = static_cast<uint64_t>(i(1));
            b->map_length = static_cast<uint64_t>(i(2));
        } else {
            b->map_offset = 0;
            b->map_length = b->size;
        }
    }

    void gl_unmap_buffer(const Call&) {
        Context* c = need_ctx();
        if (!c) return;
        Buffer* b = bound_buffer(*c, u(0));
        if (!b) return;
        b->map_pointer = 0;
        b->map_length = 0;
    }

    // apitrace records the application's writes into a mapped range as
    // memcpy(dest, src blob, n) calls.
    void memcpy_call(const Call&) {
        uint64_t dest = v(0).to_uint();
        const Value& src = v(1);
        uint64_t n = v(2).to_uint();
        if (src.kind() != Value::Kind::Blob || src.bytes().size() < n)
            bad("memcpy without its data");
        for (auto& [h, ctx] : contexts) {
            for (auto& [name, b] : ctx.share->buffers) {
                if (!b.map_pointer || dest < b.map_pointer ||
                    dest + n > b.map_pointer + b.map_length)
                    continue;
                uint64_t off = b.map_offset + (dest - b.map_pointer);
                Client cl = ctx.element_buffer == name ? Client::Index : Client::Vertex;
                write_buffer(b, off, src.blob_span().data(), n, cl);
                return;
            }
        }
        unsupported("memcpy into memory that is not a mapped buffer range");
    }

    // ---- textures ------------------------------------------------------

    // The binding point of a texture target: 0 GL_TEXTURE_2D, 1
    // GL_TEXTURE_CUBE_MAP, 2 GL_TEXTURE_2D_MULTISAMPLE; -1 for another.
    static int target_index(uint32_t target) {
        switch (target) {
            case GL_TEXTURE_2D:
                return 0;
            case GL_TEXTURE_CUBE_MAP:
                return 1;
            case GL_TEXTURE_2D_MULTISAMPLE:
                return 2;
            default:
                return -1;
        }
    }
    static Texture& default_texture(Context& c, int which) {
        return which == 1 ? c.default_cube : which == 2 ? c.default_2d_ms : c.default_2d;
    }

    Texture* bound_texture(Context& c, uint32_t target) {
        const int which = target_index(target);
        if (which < 0) {
            unsupported(fmt::format("texture target 0x{:x}", target));
            return nullptr;
        }
        uint32_t n = c.tex[c.active_texture][size_t(which)];
        if (n == 0) return &default_texture(c, which);
        auto& t = c.share->textures[n];
        t.target = target;
        return &t;
    }

    static uint32_t face_target_to_face(uint32_t target, uint32_t& base_target) {
        if (target >= GL_TEXTURE_CUBE_MAP_POSITIVE_X && target <= GL_TEXTURE_CUBE_MAP_NEGATIVE_Z) {
            base_target = GL_TEXTURE_CUBE_MAP;
            return target - GL_TEXTURE_CUBE_MAP_POSITIVE_X;
        }
        base_target = target;
        return 0;
    }

    void gl_active_texture(const Call&) {
        Context* c = need_ctx();
        if (!c) return;
        uint32_t unit = u(0) - GL_TEXTURE0;
        if (unit >= kMaxTextureUnits) return gl_error("texture unit out of range");
        c->active_texture = unit;
    }

    void gl_bind_texture(const Call&) {
        Context* c = need_ctx();
        if (!c) return;
        uint32_t target = u(0), n = u(1);
        const int which = target_index(target);
        if (which < 0) return unsupported(fmt::format("texture target 0x{:x}", target));
        if (n) {
            auto& t = c->share->textures[n];
            if (t.target && t.target != target) return gl_error("texture bound to another target");
            t.target = target;
        }
        c->tex[c->active_texture][size_t(which)] = n;
    }

    // glTexImage2DMultisample / glTexStorage2DMultisample (GL 4.6 §8.8):
    // one level of `samples` per texel, read with texelFetch(sampler2DMS).
    void gl_tex_image_2d_multisample(const Call&) {
        Context* c = need_ctx();
        if (!c) return;
        if (u(0) != GL_TEXTURE_2D_MULTISAMPLE)
            return unsupported(fmt::format("multisample texture target 0x{:x}", u(0)));
        Texture* t = bound_texture(*c, u(0));
        if (!t) return;
        const auto samples = supported_samples(std::max<int64_t>(i(1), 1));
        if (!samples)
            return gl_error(fmt::format("{} samples (at most {})", i(1), gcs::kMaxSamples));
        auto fmt = renderbuffer_format(u(2));
        if (!fmt) return unsupported(fmt::format("multisample texture format 0x{:x}", u(2)));
        const int64_t w = i(3), h = i(4);
        if (w < 1 || h < 1) return gl_error("bad size");
        TexLevel& lv = t->levels[0][0];
        if (lv.address) heap.free(lv.address);
        lv = TexLevel{};
        lv.defined = true;
        lv.w = uint32_t(w);
        lv.h = uint32_t(h);
        lv.format = *fmt;
        lv.samples = *samples;
        lv.address = new_surface(lv.w, lv.h, lv.format, lv.samples).address;
        rts.reset();
    }

    void gl_tex_parameter(const Call&) {
        Context* c = need_ctx();
        if (!c) return;
        Texture* t = bound_texture(*c, u(0));
        if (!t) return;
        uint32_t pname = u(1);
        const Value& pv = v(2);
        const Value& val =
            pv.kind() == Value::Kind::Array && !pv.elems().empty() ? pv.elems()[0] : pv;
        auto as_u = [&] { return static_cast<uint32_t>(val.to_int(arg_name(2))); };
        switch (pname) {
            case GL_TEXTURE_MIN_FILTER:
                t->min_filter = as_u();
                break;
            case GL_TEXTURE_MAG_FILTER:
                t->mag_filter = as_u();
                break;
            case GL_TEXTURE_WRAP_S:
                t->wrap_s = as_u();
                break;
            case GL_TEXTURE_WRAP_T:
                t->wrap_t = as_u();
                break;
            case GL_TEXTURE_WRAP_R:
                t->wrap_r = as_u();
                break;
            case GL_TEXTURE_MAX_ANISOTROPY_EXT:
                t->max_anisotropy = val.to_float();
                break;
            case GL_TEXTURE_MIN_LOD:
                t->min_lod = val.to_float();
                break;
            case GL_TEXTURE_MAX_LOD:
                t->max_lod = val.to_float();
                break;
            case GL_TEXTURE_BASE_LEVEL:
                t->base_level = as_u();
                break;
            case GL_TEXTURE_MAX_LEVEL:
                t->max_level = as_u();
                break;
            case GL_TEXTURE_COMPARE_MODE:
                t->compare_mode = as_u();
                break;
            case GL_TEXTURE_COMPARE_FUNC:
                t->compare_func = as_u();
                break;
            default:
                unsupported(fmt::format("texture parameter 0x{:x}", pname));
        }
    }

    // Defines (or keeps) a level's storage; returns it, or nullptr.
    TexLevel* define_level(Texture& t, uint32_t level, uint32_t face, uint32_t w, uint32_t h,
                           Format fmt, const std::string& name) {
        if (level >= gcs::kMaxLevels) {
            gl_error("level out of range");
            return nullptr;
        }
        TexLevel& lv = t.levels[level][face];
        if (lv.defined && lv.w == w && lv.h == h && lv.format == fmt) return &lv;
        if (lv.address) heap.free(lv.address);
        lv = TexLevel{};
        if (w == 0 || h == 0) return nullptr;
        lv.defined = true;
        lv.w = w;
        lv.h = h;
        lv.format = fmt;
        gcs::SurfaceLayout layout(w, h, gcs::bytes_per_texel(fmt), opt.tile);
        lv.address = alloc(layout.size_bytes(), 4096);
        (void)name;
        return &lv;
    }

    gcs::SurfaceDesc level_desc(const TexLevel& lv) const {
        gcs::SurfaceDesc s;
        s.address = lv.address;
        s.width = lv.w;
        s.height = lv.h;
        s.format = lv.format;
        s.tile = opt.tile;
        s.samples = lv.samples;
        return s;
    }

    void gl_tex_image_2d(const Call&) {
        Context* c = need_ctx();
        if (!c) return;
        uint32_t base_target;
        uint32_t face = face_target_to_face(u(0), base_target);
        Texture* t = bound_texture(*c, base_target);
        if (!t) return;
        uint32_t level = u(1);
        int64_t w = i(3), h = i(4);
        uint32_t format = u(6), type = u(7);
        if (w < 0 || h < 0) return gl_error("negative size");
        auto fmt = texture_format(format, type);
        if (!fmt)
            return unsupported(fmt::format("texture format 0x{:x} with type 0x{:x}", format, type));
        // An sRGB internal format keeps the bytes and marks them sRGB-encoded.
        const uint32_t internal = u(2);
        if ((internal == 0x8C43 /* GL_SRGB8_ALPHA8 */ || internal == 0x8C42 /* GL_SRGB_ALPHA */) &&
            *fmt == Format::RGBA8)
            fmt = Format::SRGBA8;
        TexLevel* lv = define_level(*t, level, face, uint32_t(w), uint32_t(h), *fmt, "");
        if (!lv) return;
        const Value& pixels = v(8);
        if (pixels.kind() == Value::Kind::Blob) {
            upload_texels(*lv, 0, 0, uint32_t(w), uint32_t(h), format, type, c->unpack_alignment,
                          pixels);
        } else if (!pixels.is_null()) {
            unsupported("texture data from a pixel unpack buffer");
        }
    }

    // glTexStorage2D(target, levels, internalformat, width, height):
    // immutable storage for every level at once (GL 4.6 §8.19).
    void gl_tex_storage_2d(const Call&) {
        Context* c = need_ctx();
        if (!c) return;
        const uint32_t target = u(0);
        Texture* t = bound_texture(*c, target);
        if (!t) return;
        const int64_t levels = i(1), w = i(3), h = i(4);
        auto fmt = renderbuffer_format(u(2));
        if (!fmt) return unsupported(fmt::format("texture storage format 0x{:x}", u(2)));
        if (levels < 1 || w < 1 || h < 1) return gl_error("bad size or level count");
        if (levels > int64_t(std::bit_width(uint64_t(std::max(w, h)))))
            return gl_error("too many levels");
        if (levels > int64_t(gcs::kMaxLevels))
            return unsupported(fmt::format("{} texture levels", levels));
        const uint32_t faces = target == GL_TEXTURE_CUBE_MAP ? 6 : 1;
        for (uint32_t fc = 0; fc < faces; ++fc)
            for (uint32_t l = 0; l < uint32_t(levels); ++l)
                define_level(*t, l, fc, std::max(1u, uint32_t(w) >> l),
                             std::max(1u, uint32_t(h) >> l), *fmt, "");
        // Immutable textures sample only the levels they have.
        t->max_level = std::min<uint32_t>(t->max_level, uint32_t(levels - 1));
    }

    void upload_texels(const TexLevel& lv, uint32_t x, uint32_t y, uint32_t w, uint32_t h,
                       uint32_t format, uint32_t type, uint32_t align, const Value& pixels) {
        uint64_t need = client_image_bytes(format, type, w, h, align);
        if (pixels.bytes().size() < need)
            bad(fmt::format("pixel data of {} bytes, {} needed", pixels.bytes().size(), need));
        gcs::WriteSurfacePkt p;
        p.dst = level_desc(lv);
        p.x = x;
        p.y = y;
        p.w = w;
        p.h = h;
        p.client = Client::Texture;
        p.data = convert_image(format, type, lv.format, w, h, align, pixels.blob_span());
        emit(std::move(p));
    }

    void gl_tex_sub_image_2d(const Call&) {
        Context* c = need_ctx();
        if (!c) return;
        uint32_t base_target;
        uint32_t face = face_target_to_face(u(0), base_target);
        Texture* t = bound_texture(*c, base_target);
        if (!t) return;
        uint32_t level = u(1);
        int64_t x = i(2), y = i(3), w = i(4), h = i(5);
        uint32_t format = u(6), type = u(7);
        if (level >= gcs::kMaxLevels || !t->levels[level][face].defined)
            return gl_error("level not defined");
        TexLevel& lv = t->levels[level][face];
        if (x < 0 || y < 0 || w < 0 || h < 0 || x + w > lv.w || y + h > lv.h)
            return gl_error("region out of bounds");
        auto fmt = texture_format(format, type);
        if (!fmt)
            return unsupported(fmt::format("texture format 0x{:x} with type 0x{:x}", format, type));
        if (*fmt != lv.format && !(lv.format == Format::RGBA8 && *fmt == Format::RGBX8) &&
            !(lv.format == Format::SRGBA8 && *fmt == Format::RGBA8))
            return unsupported(
                fmt::format("glTexSubImage2D of format 0x{:x}/0x{:x} into a level of format {}",
                            format, type, gcs::format_info(lv.format).name));
        if (w == 0 || h == 0) return;
        const Value& pixels = v(8);
        if (pixels.kind() != Value::Kind::Blob)
            return unsupported("texture data from a pixel unpack buffer");
        upload_texels(lv, uint32_t(x), uint32_t(y), uint32_t(w), uint32_t(h), format, type,
                      c->unpack_alignment, pixels);
    }

    void gl_pixel_store(const Call&) {
        Context* c = need_ctx();
        if (!c) return;
        uint32_t pname = u(0);
        int64_t val = i(1);
        if (pname == GL_UNPACK_ALIGNMENT) {
            if (val != 1 && val != 2 && val != 4 && val != 8) return gl_error("bad alignment");
            c->unpack_alignment = uint32_t(val);
        } else if (pname == GL_PACK_ALIGNMENT || pname == GL_PACK_ROW_LENGTH ||
                   pname == GL_PACK_SKIP_ROWS || pname == GL_PACK_SKIP_PIXELS) {
            // Only affects glReadPixels.
        } else if (val != 0) {
            unsupported(fmt::format("pixel store parameter 0x{:x} = {}", pname, val));
        }
    }

    void gl_generate_mipmap(const Call&) {
        Context* c = need_ctx();
        if (!c) return;
        Texture* t = bound_texture(*c, u(0));
        if (!t) return;
        uint32_t faces = u(0) == GL_TEXTURE_CUBE_MAP ? 6 : 1;
        const TexLevel& base = t->levels[0][0];
        if (!base.defined) return gl_error("base level not defined");
        uint32_t n = std::bit_width(std::max(base.w, base.h));
        for (uint32_t fc = 0; fc < faces; ++fc) {
            if (!t->levels[0][fc].defined) return gl_error("cube face not defined");
            for (uint32_t l = 1; l < n && l < gcs::kMaxLevels; ++l)
                define_level(*t, l, fc, std::max(1u, base.w >> l), std::max(1u, base.h >> l),
                             base.format, "");
        }
        gcs::TextureDesc d = texture_desc(*t, u(0));
        d.levels = static_cast<uint8_t>(std::min<uint32_t>(n, gcs::kMaxLevels));
        emit(gcs::GenerateMipmapPkt{d});
    }

    std::optional<Format> copy_format(uint32_t internalformat) {
        switch (internalformat) {
            case GL_RGBA:
                return Format::RGBA8;
            case GL_RGB:
                return Format::RGBX8;
            case GL_LUMINANCE:
                return Format::L8;
            case GL_LUMINANCE_ALPHA:
                return Format::LA8;
            case GL_ALPHA:
                return Format::A8;
            default:
                return renderbuffer_format(internalformat);
        }
    }

    void gl_copy_tex_image_2d(const Call& call) {
        Context* c = need_ctx();
        if (!c) return;
        const bool sub = call.name() == "glCopyTexSubImage2D";
        uint32_t base_target;
        uint32_t face = face_target_to_face(u(0), base_target);
        Texture* t = bound_texture(*c, base_target);
        if (!t) return;
        uint32_t level = u(1);
        auto src = framebuffer_targets(*c, c->read_framebuffer);
        if (!src || !src->color.valid()) return gl_error("no readable colour buffer");
        if (src->color.samples > 1) return gl_error("copy from a multisample read buffer");
        int32_t dx = 0, dy = 0, x, y, w, h;
        TexLevel* lv;
        if (sub) {
            dx = int32_t(i(2));
            dy = int32_t(i(3));
            x = int32_t(i(4));
            y = int32_t(i(5));
            w = int32_t(i(6));
            h = int32_t(i(7));
            if (level >= gcs::kMaxLevels || !t->levels[level][face].defined)
                return gl_error("level not defined");
            lv = &t->levels[level][face];
        } else {
            auto fmt = copy_format(u(2));
            if (!fmt) return unsupported(fmt::format("copy to internal format 0x{:x}", u(2)));
            x = int32_t(i(3));
            y = int32_t(i(4));
            w = int32_t(i(5));
            h = int32_t(i(6));
            if (w < 0 || h < 0) return gl_error("negative size");
            lv = define_level(*t, level, face, uint32_t(w), uint32_t(h), *fmt, "");
            if (!lv) return;
        }
        emit_render_targets(*c);
        emit(gcs::CopySurfacePkt{src->color, level_desc(*lv), x, y, dx, dy, uint32_t(w),
                                 uint32_t(h)});
    }

    gcs::TextureDesc texture_desc(const Texture& t, uint32_t target) const {
        gcs::TextureDesc d;
        d.type = target == GL_TEXTURE_CUBE_MAP ? gcs::TextureType::Cube : gcs::TextureType::Tex2D;
        d.faces = target == GL_TEXTURE_CUBE_MAP ? 6 : 1;
        d.tile = opt.tile;
        d.min_filter = t.min_filter;
        d.mag_filter = t.mag_filter;
        d.wrap_s = t.wrap_s;
        d.wrap_t = t.wrap_t;
        d.wrap_r = t.wrap_r;
        d.max_anisotropy = t.max_anisotropy;
        d.min_lod = t.min_lod;
        d.max_lod = t.max_lod;
        d.base_level = t.base_level;
        d.max_level = t.max_level;
        d.compare_mode = t.compare_mode;
        d.compare_func = t.compare_func;
        // Completeness (GL ES 3.2 §8.17): the base level and, for mipmap
        // filters, the whole chain down to 1x1, consistent in size and format.
        const uint32_t b = t.base_level;
        if (b >= gcs::kMaxLevels) return d;
        const TexLevel& base = t.levels[b][0];
        if (!base.defined) return d;
        d.format = base.format;
        d.width = base.w;
        d.height = base.h;
        if (target == GL_TEXTURE_2D_MULTISAMPLE) {
            // One level, no sampler state (texelFetch only): always complete.
            d.samples = base.samples;
            d.levels = 1;
            d.address[0][0] = base.address;
            d.complete = true;
            return d;
        }
        for (uint32_t fc = 0; fc < d.faces; ++fc) {
            const TexLevel& lv = t.levels[b][fc];
            if (!lv.defined || lv.w != base.w || lv.h != base.h || lv.format != base.format)
                return d;
            if (d.faces == 6 && lv.w != lv.h) return d;
        }
        uint32_t n = 1;
        if (is_mipmap_filter(t.min_filter)) {
            const uint32_t chain = std::bit_width(std::max(base.w, base.h));
            const uint32_t last =
                std::min<uint32_t>({b + chain - 1, t.max_level, gcs::kMaxLevels - 1});
            if (last < b) return d;
            n = last - b + 1;
            for (uint32_t l = 1; l < n; ++l) {
                for (uint32_t fc = 0; fc < d.faces; ++fc) {
                    const TexLevel& lv = t.levels[b + l][fc];
                    if (!lv.defined || lv.w != std::max(1u, base.w >> l) ||
                        lv.h != std::max(1u, base.h >> l) || lv.format != base.format)
                        return d;
                }
            }
        }
        // Addresses are stored from level 0; levels below the base are unused.
        d.levels = static_cast<uint8_t>(b + n);
        for (uint32_t l = 0; l < b + n; ++l)
            for (uint32_t fc = 0; fc < d.faces; ++fc) d.address[l][fc] = t.levels[l][fc].address;
        // The descriptor's size is level 0's, from which every level's follows.
        d.width = b == 0 ? base.w : base.w << b;
        d.height = b == 0 ? base.h : base.h << b;
        d.complete = true;
        return d;
    }

    // ---- renderbuffers and framebuffers -------------------------------

    void gl_bind_renderbuffer(const Call&) {
        Context* c = need_ctx();
        if (!c) return;
        c->renderbuffer = u(1);
        if (c->renderbuffer) c->share->renderbuffers.try_emplace(c->renderbuffer);
    }

    void gl_renderbuffer_storage(const Call& call) {
        Context* c = need_ctx();
        if (!c) return;
        if (!c->renderbuffer) return gl_error("no renderbuffer bound");
        const bool ms = call.name() == "glRenderbufferStorageMultisample";
        size_t a = ms ? 2 : 1;
        const auto samples = ms ? supported_samples(i(1)) : std::optional<uint8_t>(1);
        if (!samples)
            return gl_error(fmt::format("{} samples (at most {})", i(1), gcs::kMaxSamples));
        auto fmt = renderbuffer_format(u(a));
        if (!fmt) return unsupported(fmt::format("renderbuffer format 0x{:x}", u(a)));
        int64_t w = i(a + 1), h = i(a + 2);
        if (w <= 0 || h <= 0) return gl_error("bad size");
        Renderbuffer& rb = c->share->renderbuffers[c->renderbuffer];
        if (rb.address) heap.free(rb.address);
        rb.w = uint32_t(w);
        rb.h = uint32_t(h);
        rb.format = *fmt;
        rb.samples = *samples;
        rb.address = new_surface(rb.w, rb.h, rb.format, rb.samples).address;
        stats.render_targets[fmt::format("renderbuffer {}", c->renderbuffer)] = {rb.w, rb.h,
                                                                                 rb.format};
        rts.reset();
    }

    // A multisample count asked for: none (0) is single-sampled; otherwise
    // the smallest supported count of at least max(2, n), as Mesa picks it.
    static std::optional<uint8_t> supported_samples(int64_t n) {
        if (n <= 0) return 1;
        for (uint32_t k : {2u, 4u, 8u})
            if (n <= int64_t(k)) return uint8_t(k);
        return std::nullopt;
    }

    void gl_bind_framebuffer(const Call&) {
        Context* c = need_ctx();
        if (!c) return;
        uint32_t target = u(0);
        if (target != GL_FRAMEBUFFER && target != GL_DRAW_FRAMEBUFFER &&
            target != GL_READ_FRAMEBUFFER)
            return gl_error("bad target");
        const uint32_t name = u(1);
        if (name) c->framebuffers.try_emplace(name);
        if (target != GL_READ_FRAMEBUFFER) c->framebuffer = name;
        if (target != GL_DRAW_FRAMEBUFFER) c->read_framebuffer = name;
    }

    // The framebuffer object glFramebuffer* calls on `target` change.
    Framebuffer* target_framebuffer(Context& c, uint32_t target) {
        const uint32_t name = target == GL_READ_FRAMEBUFFER ? c.read_framebuffer : c.framebuffer;
        if (!name) {
            gl_error("default framebuffer bound");
            return nullptr;
        }
        return &c.framebuffers[name];
    }

    Attachment* attachment_point(Framebuffer& fb, uint32_t att, Attachment** second) {
        *second = nullptr;
        switch (att) {
            case GL_COLOR_ATTACHMENT0:
                return &fb.color;
            case GL_COLOR_ATTACHMENT1:
            case GL_COLOR_ATTACHMENT2:
            case GL_COLOR_ATTACHMENT3:
                return &fb.color_more[att - GL_COLOR_ATTACHMENT1];
            case GL_DEPTH_ATTACHMENT:
                return &fb.depth;
            case GL_STENCIL_ATTACHMENT:
                return &fb.stencil;
            case GL_DEPTH_STENCIL_ATTACHMENT:
                *second = &fb.stencil;
                return &fb.depth;
        }
        unsupported(fmt::format("framebuffer attachment 0x{:x}", att));
        return nullptr;
    }

    void gl_framebuffer_texture_2d(const Call&) {
        Context* c = need_ctx();
        if (!c) return;
        Framebuffer* fb = target_framebuffer(*c, u(0));
        if (!fb) return;
        Attachment* second;
        Attachment* a = attachment_point(*fb, u(1), &second);
        if (!a) return;
        uint32_t base_target;
        Attachment att;
        att.face = face_target_to_face(u(2), base_target);
        att.name = u(3);
        att.level = u(4);
        att.kind = att.name ? Attachment::Tex : Attachment::None;
        *a = att;
        if (second) *second = att;
        rts.reset();
    }

    void gl_framebuffer_renderbuffer(const Call&) {
        Context* c = need_ctx();
        if (!c) return;
        Framebuffer* fb = target_framebuffer(*c, u(0));
        if (!fb) return;
        Attachment* second;
        Attachment* a = attachment_point(*fb, u(1), &second);
        if (!a) return;
        Attachment att;
        att.name = u(3);
        att.kind = att.name ? Attachment::Rb : Attachment::None;
        *a = att;
        if (second) *second = att;
        rts.reset();
    }

    std::optional<gcs::SurfaceDesc> attachment_surface(Context& c, const Attachment& a,
                                                       const char* what) {
        if (a.kind == Attachment::None) return gcs::SurfaceDesc{};
        if (a.kind == Attachment::Rb) {
            auto it = c.share->renderbuffers.find(a.name);
            if (it == c.share->renderbuffers.end() || !it->second.address) return std::nullopt;
            const auto& rb = it->second;
            gcs::SurfaceDesc s;
            s.address = rb.address;
            s.width = rb.w;
            s.height = rb.h;
            s.format = rb.format;
            s.tile = opt.tile;
            s.samples = rb.samples;
            return s;
        }
        auto it = c.share->textures.find(a.name);
        if (it == c.share->textures.end() || a.level >= gcs::kMaxLevels) return std::nullopt;
        const TexLevel& lv = it->second.levels[a.level][a.face];
        if (!lv.defined) return std::nullopt;
        stats.render_targets[fmt::format("texture {} level {} {}", a.name, a.level, what)] = {
            lv.w, lv.h, lv.format};
        return level_desc(lv);
    }

    // The current draw framebuffer's surfaces, or nullopt when incomplete;
    // colour targets 1 .. 3 into `more` when asked for (none for the window).
    std::optional<gcs::RenderTargetsPkt> current_targets(Context& c,
                                                         gcs::MoreColorTargetsPkt* more = nullptr) {
        return framebuffer_targets(c, c.framebuffer, more);
    }

    // Framebuffer `name`'s surfaces (0: the window's), or nullopt when incomplete.
    std::optional<gcs::RenderTargetsPkt> framebuffer_targets(
        Context& c, uint32_t name, gcs::MoreColorTargetsPkt* more = nullptr) {
        gcs::RenderTargetsPkt p;
        if (more) *more = {};
        if (name == 0) {
            auto it = surfaces.find(c.draw_surface);
            if (it == surfaces.end() || !it->second.color.valid()) return std::nullopt;
            p.color = it->second.color;
            p.depth = it->second.depth;
            p.stencil = it->second.depth;
            return p;
        }
        Framebuffer& fb = c.framebuffers[name];
        auto col = attachment_surface(c, fb.color, "colour");
        auto dep = attachment_surface(c, fb.depth, "depth");
        auto stn = attachment_surface(c, fb.stencil, "stencil");
        if (!col || !dep || !stn) return std::nullopt;
        if (!col->valid() && !dep->valid() && !stn->valid()) return std::nullopt;
        // GL ES 2.0 requires attachments of one size (§4.4.5), and ES 3.2 of
        // one sample count (§9.4.2, FRAMEBUFFER_INCOMPLETE_MULTISAMPLE).
        uint32_t w = 0, h = 0, samples = 0;
        for (const auto* s : {&*col, &*dep, &*stn}) {
            if (!s->valid()) continue;
            if (w && (s->width != w || s->height != h || s->samples != samples))
                return std::nullopt;
            w = s->width;
            h = s->height;
            samples = s->samples;
        }
        if (col->valid() && gcs::format_info(col->format).depth) return std::nullopt;
        if (dep->valid() && !gcs::format_info(dep->format).depth) return std::nullopt;
        if (stn->valid() && !gcs::format_info(stn->format).stencil) return std::nullopt;
        p.color = *col;
        p.depth = *dep;
        p.stencil = *stn;
        // Colour targets 1 .. 3 follow (same size as the rest).
        for (uint32_t k = 1; k < gcs::kMaxColorTargets; ++k) {
            if (!fb.draw_more[k - 1]) continue;
            auto s = attachment_surface(c, fb.color_more[k - 1], "colour");
            if (!s) return std::nullopt;
            if (!s->valid()) continue;
            if (gcs::format_info(s->format).depth ||
                (w && (s->width != w || s->height != h || s->samples != samples)))
                return std::nullopt;
            if (more) more->color[k - 1] = *s;
        }
        return p;
    }

    // Whether draw buffer 0 is GL_NONE (glDrawBuffer(s)) on the draw framebuffer.
    static bool draw_none(const Context& c) {
        auto fb = c.framebuffers.find(c.framebuffer);
        return c.framebuffer ? fb != c.framebuffers.end() && fb->second.draw_none
                             : c.default_draw_none;
    }

    // glBlitFramebuffer (GL 4.6 §18.3.1, ES 3.2 §16.2.1): the read
    // framebuffer's colour buffer into the draw framebuffer's, scaled with
    // NEAREST or LINEAR filtering (a multisample read buffer is resolved),
    // and its depth and stencil, NEAREST.
    void gl_blit_framebuffer(const Call&) {
        Context* c = need_ctx();
        if (!c) return;
        const int64_t sx0 = i(0), sy0 = i(1), sx1 = i(2), sy1 = i(3), dx0 = i(4), dy0 = i(5),
                      dx1 = i(6), dy1 = i(7);
        const uint32_t mask = u(8), filter = u(9);
        if (filter != GL_NEAREST && filter != GL_LINEAR)
            return gl_error(fmt::format("filter 0x{:x}", filter));
        if (mask & ~uint32_t(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT | GL_STENCIL_BUFFER_BIT))
            return gl_error(fmt::format("mask 0x{:x}", mask));
        if ((mask & (GL_DEPTH_BUFFER_BIT | GL_STENCIL_BUFFER_BIT)) && filter != GL_NEAREST)
            return gl_error("depth or stencil blit with LINEAR filtering");
        if (sx1 < sx0 || sy1 < sy0 || dx1 < dx0 || dy1 < dy0)
            return unsupported("mirrored glBlitFramebuffer");
        if (c->st.scissor) return unsupported("glBlitFramebuffer with the scissor test enabled");
        gcs::MoreColorTargetsPkt more;
        auto src = framebuffer_targets(*c, c->read_framebuffer);
        auto dst = current_targets(*c, &more);
        if (!src || !dst) return gl_error("framebuffer incomplete");
        const uint32_t sw = uint32_t(sx1 - sx0), sh = uint32_t(sy1 - sy0), w = uint32_t(dx1 - dx0),
                       h = uint32_t(dy1 - dy0);
        if (!sw || !sh || !w || !h) return;
        if (src->color.samples > 1 && (sw != w || sh != h))
            return gl_error("a multisample resolve between rectangles of different sizes");
        // Depth and stencil (ES 3.2 §16.2.1: both buffers of one format,
        // else INVALID_OPERATION; a buffer either framebuffer lacks is skipped).
        for (const auto& [bit, aspect] :
             {std::pair{uint32_t(GL_DEPTH_BUFFER_BIT), gcs::kCopyDepth},
              std::pair{uint32_t(GL_STENCIL_BUFFER_BIT), gcs::kCopyStencil}}) {
            if (!(mask & bit)) continue;
            const gcs::SurfaceDesc& from = bit == GL_DEPTH_BUFFER_BIT ? src->depth : src->stencil;
            const gcs::SurfaceDesc& to = bit == GL_DEPTH_BUFFER_BIT ? dst->depth : dst->stencil;
            if (!from.valid() || !to.valid()) continue;
            if (from.format != to.format)
                return gl_error("depth or stencil blit between different formats");
            if (to.samples > 1)
                return unsupported("glBlitFramebuffer into a multisample draw buffer");
            gcs::CopySurfacePkt p{from, to, int32_t(sx0), int32_t(sy0), int32_t(dx0), int32_t(dy0),
                                  w,    h};
            p.src_w = sw;
            p.src_h = sh;
            p.client = Client::Depth;
            p.aspects = aspect;
            emit(std::move(p));
        }
        if (!(mask & GL_COLOR_BUFFER_BIT) || !src->color.valid())
            return;  // no read buffer: no colour is copied
        std::vector<gcs::SurfaceDesc> targets;
        if (!draw_none(*c) && dst->color.valid()) targets.push_back(dst->color);
        for (const auto& m : more.color)
            if (m.valid()) targets.push_back(m);
        for (const gcs::SurfaceDesc& d : targets) {
            if (d.samples > 1)
                return unsupported("glBlitFramebuffer into a multisample draw buffer");
            if (src->color.format != d.format &&
                (src->color.format == Format::SRGBA8 || d.format == Format::SRGBA8))
                return unsupported("glBlitFramebuffer between sRGB and linear formats");
            gcs::CopySurfacePkt p{
                src->color, d, int32_t(sx0), int32_t(sy0), int32_t(dx0), int32_t(dy0), w, h};
            p.src_w = sw;
            p.src_h = sh;
            p.linear = filter == GL_LINEAR && (sw != w || sh != h);
            p.client = Client::Color;
            emit(std::move(p));
        }
    }

    bool emit_render_targets(Context& c) {
        gcs::MoreColorTargetsPkt more;
        auto t = current_targets(c, &more);
        if (!t) {
            gl_error("framebuffer incomplete");
            return false;
        }
        if (!rts || !(*rts == *t)) {
            rts = *t;
            emit(gcs::RenderTargetsPkt(*t));
        }
        // MORE_COLOR_TARGETS only when they change (never for one target).
        if (!(more == more_rts)) {
            more_rts = more;
            emit(gcs::MoreColorTargetsPkt(more));
        }
        return true;
    }

    // ---- shaders and programs ------------------------------------------

    shader::Dialect dialect() {
        const Context* c = ctx();
        return c && c->desktop ? shader::Dialect::Desktop : shader::Dialect::ES;
    }

    void gl_create_shader(const Call& call) {
        Context* c = need_ctx();
        if (!c || !call.has_ret) return;
        uint32_t n = static_cast<uint32_t>(call.ret.to_int());
        if (!n) return;
        Shader s;
        s.type = u(0);
        if (s.type != GL_VERTEX_SHADER && s.type != GL_FRAGMENT_SHADER &&
            s.type != GL_TESS_CONTROL_SHADER && s.type != GL_TESS_EVALUATION_SHADER)
            return unsupported(fmt::format("shader type 0x{:x}", s.type));
        c->share->shaders[n] = s;
    }

    void gl_shader_source(const Call&) {
        Context* c = need_ctx();
        if (!c) return;
        auto it = c->share->shaders.find(u(0));
        if (it == c->share->shaders.end()) return gl_error("unknown shader");
        int64_t count = i(1);
        const Value& strings = v(2);
        const Value& lengths = v(3);
        std::string src;
        std::vector<const Value*> parts;
        if (strings.kind() == Value::Kind::Array) {
            for (const auto& e : strings.elems()) parts.push_back(&e);
        } else {
            parts.push_back(&strings);
        }
        std::vector<int64_t> lens;
        if (lengths.kind() == Value::Kind::Array)
            for (const auto& e : lengths.elems()) lens.push_back(e.to_int());
        for (int64_t k = 0; k < count && k < int64_t(parts.size()); ++k) {
            std::string s = parts[size_t(k)]->bytes();
            if (k < int64_t(lens.size()) && lens[size_t(k)] >= 0 &&
                size_t(lens[size_t(k)]) < s.size())
                s.resize(size_t(lens[size_t(k)]));
            src += s;
        }
        it->second.source = src;
    }

    static shader::Stage stage_of(uint32_t type) {
        switch (type) {
            case GL_VERTEX_SHADER:
                return shader::Stage::Vertex;
            case GL_TESS_CONTROL_SHADER:
                return shader::Stage::TessControl;
            case GL_TESS_EVALUATION_SHADER:
                return shader::Stage::TessEval;
            default:
                return shader::Stage::Fragment;
        }
    }

    void gl_compile_shader(const Call&) {
        Context* c = need_ctx();
        if (!c) return;
        auto it = c->share->shaders.find(u(0));
        if (it == c->share->shaders.end()) return gl_error("unknown shader");
        Shader& s = it->second;
        s.compiled = s.source;
        s.was_compiled = true;
        ++stats.shaders_compiled;
        try {
            shader::check_compiles({stage_of(s.type), s.compiled, fmt::format("shader {}", u(0))},
                                   dialect());
        } catch (const Error& e) {
            bad(fmt::format("the shader does not compile:\n{}", e.what()));
        }
    }

    void gl_create_program(const Call& call) {
        Context* c = need_ctx();
        if (!c || !call.has_ret) return;
        uint32_t n = static_cast<uint32_t>(call.ret.to_int());
        if (n) c->share->programs[n] = Program{};
    }

    Program* program(Context& c, uint32_t n) {
        auto it = c.share->programs.find(n);
        if (it == c.share->programs.end()) {
            gl_error("unknown program");
            return nullptr;
        }
        return &it->second;
    }

    void gl_attach_shader(const Call&) {
        Context* c = need_ctx();
        if (!c) return;
        Program* p = program(*c, u(0));
        if (!p) return;
        uint32_t s = u(1);
        if (!c->share->shaders.count(s)) return gl_error("unknown shader");
        if (std::find(p->attached.begin(), p->attached.end(), s) == p->attached.end()) {
            p->attached.push_back(s);
            ++c->share->shaders[s].attached;
        }
    }

    void release_shader(Context& c, uint32_t s) {
        auto it = c.share->shaders.find(s);
        if (it == c.share->shaders.end()) return;
        if (it->second.attached) --it->second.attached;
        if (it->second.delete_pending && it->second.attached == 0) c.share->shaders.erase(it);
    }

    void gl_detach_shader(const Call&) {
        Context* c = need_ctx();
        if (!c) return;
        Program* p = program(*c, u(0));
        if (!p) return;
        auto it = std::find(p->attached.begin(), p->attached.end(), u(1));
        if (it == p->attached.end()) return gl_error("shader not attached");
        p->attached.erase(it);
        release_shader(*c, u(1));
    }

    void gl_delete_shader(const Call&) {
        Context* c = need_ctx();
        if (!c) return;
        auto it = c->share->shaders.find(u(0));
        if (it == c->share->shaders.end()) return;
        if (it->second.attached)
            it->second.delete_pending = true;
        else
            c->share->shaders.erase(it);
    }

    void gl_delete_program(const Call&) {
        Context* c = need_ctx();
        if (!c) return;
        uint32_t n = u(0);
        auto it = c->share->programs.find(n);
        if (it == c->share->programs.end()) return;
        if (c->program == n) {
            it->second.delete_pending = true;
            return;
        }
        auto attached = it->second.attached;
        c->share->programs.erase(it);
        for (uint32_t s : attached) release_shader(*c, s);
    }

    void gl_bind_attrib_location(const Call&) {
        Context* c = need_ctx();
        if (!c) return;
        Program* p = program(*c, u(0));
        if (!p) return;
        p->attrib_bindings[v(2).bytes()] = u(1);
    }

    // glBindFragDataLocation(program, color, name) (GL 4.6 §15.2.3): which
    // colour target a fragment output writes, from the next link on.
    void gl_bind_frag_data_location(const Call&) {
        Context* c = need_ctx();
        if (!c) return;
        Program* p = program(*c, u(0));
        if (!p) return;
        if (u(1) >= gcs::kMaxColorTargets) return gl_error(fmt::format("colour number {}", u(1)));
        p->frag_data_bindings[v(2).bytes()] = u(1);
    }

    void gl_link_program(const Call& call) {
        Context* c = need_ctx();
        if (!c) return;
        uint32_t n = u(0);
        Program* p = program(*c, n);
        if (!p) return;
        std::vector<shader::ShaderSource> srcs;
        gcs::ProgramPkt pkt;
        ProgramInfo info;
        for (uint32_t s : p->attached) {
            const Shader& sh = c->share->shaders[s];
            if (!sh.was_compiled) bad(fmt::format("shader {} was never compiled", s));
            std::string label = fmt::format("shader {}", s);
            srcs.push_back({stage_of(sh.type), sh.compiled, label});
            pkt.shaders.push_back({static_cast<uint8_t>(stage_of(sh.type)), label, sh.compiled});
            info.shaders.push_back(
                fmt::format("{} ({})", label, shader::stage_name(stage_of(sh.type))));
        }
        shader::LinkedProgram lp;
        try {
            lp = shader::link_program(srcs, p->attrib_bindings, dialect());
        } catch (const Error& e) {
            bad(fmt::format("the program does not link:\n{}", e.what()));
        }
        // The compiled outputs keep the locations the shaders (or glslang's
        // mapping, in declaration order) gave them: a binding that agrees is
        // followed, one that moves an output is not modelled. A binding of a
        // name the program does not output is ignored, as in GL.
        for (const auto& [name, loc] : p->frag_data_bindings)
            for (const auto& o : lp.iface.outputs)
                if (o.name == name && o.location != loc)
                    return unsupported(fmt::format(
                        "glBindFragDataLocation of output {} to colour {} (the shader writes "
                        "it at location {})",
                        name, loc, o.location));
        auto linked = std::make_shared<Linked>();
        linked->gpu_id = ++next_gpu_program;
        linked->iface = lp.iface;
        linked->uniforms.assign(lp.iface.default_block_size, 0);
        linked->sampler_units.assign(lp.iface.num_sampler_slots, 0);
        linked->block_bindings.assign(lp.iface.blocks.size(), 0);
        for (size_t b = 0; b < lp.iface.blocks.size(); ++b) {
            if (lp.iface.blocks[b].initial_binding >= kMaxUniformBufferBindings)
                bad(fmt::format(
                    "uniform block {} at binding {}: there are {} uniform buffer binding points",
                    lp.iface.blocks[b].name, lp.iface.blocks[b].initial_binding,
                    kMaxUniformBufferBindings));
            linked->block_bindings[b] = lp.iface.blocks[b].initial_binding;
        }
        const bool tcs = lp.stage(shader::Stage::TessControl) != nullptr;
        const bool tes = lp.stage(shader::Stage::TessEval) != nullptr;
        if (tcs != tes)
            bad("a program with only one of the tessellation control and evaluation shaders is not "
                "supported");
        linked->tessellated = tcs && tes;
        p->linked = linked;
        pkt.id = linked->gpu_id;
        pkt.dialect = static_cast<uint8_t>(dialect());
        for (const auto& [name, loc] : p->attrib_bindings)
            pkt.attrib_bindings.push_back({name, loc});
        emit(std::move(pkt));
        info.gpu_id = linked->gpu_id;
        info.app_id = n;
        info.link_call = call.no;
        info.uniforms = lp.iface.uniforms.size();
        for (const auto& un : lp.iface.uniforms) info.samplers += un.is_sampler() ? 1 : 0;
        info.uniforms -= info.samplers;
        info.attributes = lp.iface.attributes.size();
        info.uniform_block_bytes = lp.iface.default_block_size;
        stats.programs.push_back(info);
    }

    void gl_use_program(const Call&) {
        Context* c = need_ctx();
        if (!c) return;
        uint32_t n = u(0);
        if (n && !c->share->programs.count(n)) return gl_error("unknown program");
        uint32_t old = c->program;
        c->program = n;
        if (old && old != n) {
            auto it = c->share->programs.find(old);
            if (it != c->share->programs.end() && it->second.delete_pending) {
                auto attached = it->second.attached;
                c->share->programs.erase(it);
                for (uint32_t s : attached) release_shader(*c, s);
            }
        }
    }

    void gl_get_uniform_location(const Call& call) {
        Context* c = need_ctx();
        if (!c || !call.has_ret) return;
        Program* p = program(*c, u(0));
        if (!p || !p->linked) return;
        int64_t trace_loc = call.ret.to_int();
        if (trace_loc < 0) return;
        auto ours = p->linked->iface.uniform_location(v(1).bytes());
        p->linked->locations[trace_loc] = ours ? int64_t(*ours) : -1;
    }

    void gl_get_uniform_block_index(const Call& call) {
        Context* c = need_ctx();
        if (!c || !call.has_ret) return;
        Program* p = program(*c, u(0));
        if (!p || !p->linked) return;
        const int64_t trace_index = call.ret.to_int();
        if (trace_index < 0 || uint64_t(trace_index) == GL_INVALID_INDEX) return;
        auto ours = p->linked->iface.block_index(v(1).bytes());
        if (!ours)
            bad(fmt::format("uniform block {} is active in the capture but not here",
                            v(1).bytes()));
        p->linked->block_indices[trace_index] = *ours;
    }

    void gl_uniform_block_binding(const Call&) {
        Context* c = need_ctx();
        if (!c) return;
        Program* p = program(*c, u(0));
        if (!p || !p->linked) return gl_error("program not linked");
        auto it = p->linked->block_indices.find(i(1));
        if (it == p->linked->block_indices.end())
            return unsupported(fmt::format(
                "uniform block index {} was never returned by glGetUniformBlockIndex", i(1)));
        if (u(2) >= kMaxUniformBufferBindings) return gl_error("binding out of range");
        p->linked->block_bindings[it->second] = u(2);
    }

    void gl_get_attrib_location(const Call& call) {
        Context* c = need_ctx();
        if (!c || !call.has_ret) return;
        Program* p = program(*c, u(0));
        if (!p || !p->linked) return;
        int64_t trace_loc = call.ret.to_int();
        auto ours = p->linked->iface.attribute_location(v(1).bytes());
        if (trace_loc >= 0 && ours && int64_t(*ours) != trace_loc) {
            unsupported(
                fmt::format("attribute {} is at location {} in the capture but {} here, and "
                            "the trace has no glBindAttribLocation for it",
                            v(1).bytes(), trace_loc, *ours));
        }
    }

    // Our uniform location for an application location, or -1 to ignore.
    int64_t our_location(Linked& l, int64_t trace_loc) {
        if (trace_loc < 0) return -1;
        auto it = l.locations.find(trace_loc);
        if (it != l.locations.end()) return it->second;
        // An array element the application reached by adding to the location
        // it got for element 0.
        int64_t best = -1;
        for (const auto& [tl, ol] : l.locations)
            if (tl < trace_loc && tl > best && ol >= 0) best = tl;
        if (best >= 0) {
            int64_t base = l.locations[best];
            uint32_t elem = 0;
            const shader::Uniform* un = l.iface.uniform_at(uint32_t(base), &elem);
            if (un && elem + (trace_loc - best) < un->array_size) return base + (trace_loc - best);
        }
        unsupported(fmt::format("uniform location {} was never returned by glGetUniformLocation",
                                trace_loc));
        return -1;
    }

    enum class UKind { Float, Int, UInt, Matrix };

    void set_uniform(UKind kind, uint32_t cols, uint32_t rows, int64_t loc, uint64_t count,
                     const std::vector<double>& values, bool transpose) {
        Context* c = need_ctx();
        if (!c) return;
        if (!c->program) return gl_error("no program in use");
        Program* p = program(*c, c->program);
        if (!p || !p->linked) return gl_error("program not linked");
        Linked& l = *p->linked;
        int64_t ours = our_location(l, loc);
        if (ours < 0) return;
        uint32_t elem = 0;
        const shader::Uniform* un = l.iface.uniform_at(uint32_t(ours), &elem);
        if (!un) return gl_error("no uniform at location");
        const uint32_t t = un->gl_type;
        const uint32_t ucols = shader::gl_type_columns(t), urows = shader::gl_type_components(t);
        const bool is_bool =
            t == GL_BOOL || t == GL_BOOL_VEC2 || t == GL_BOOL_VEC3 || t == GL_BOOL_VEC4;
        const bool is_int = t == GL_INT || t == GL_INT_VEC2 || t == GL_INT_VEC3 || t == GL_INT_VEC4;
        const bool is_uint = t == GL_UNSIGNED_INT || t == GL_UNSIGNED_INT_VEC2 ||
                             t == GL_UNSIGNED_INT_VEC3 || t == GL_UNSIGNED_INT_VEC4;
        if (ucols != cols || urows != rows) return gl_error("size mismatch");
        if (un->is_sampler()) {
            if (kind != UKind::Int || cols != 1 || rows != 1)
                return gl_error("samplers take glUniform1i");
        } else if (kind == UKind::Matrix) {
            if (ucols < 2) return gl_error("not a matrix");
        } else if (kind == UKind::Float) {
            if ((is_int || is_uint) || ucols > 1) return gl_error("type mismatch");
        } else if (kind == UKind::Int) {
            if (!is_int && !is_bool) return gl_error("type mismatch");
        } else if (kind == UKind::UInt) {
            if (!is_uint && !is_bool) return gl_error("type mismatch");
        }
        if (count > 1 && un->array_size == 1) return gl_error("count > 1 for a non-array");
        const uint64_t n = std::min<uint64_t>(count, un->array_size - elem);
        const uint32_t per = cols * rows;
        if (values.size() < n * per) bad("fewer uniform values than count says");
        for (uint64_t e = 0; e < n; ++e) {
            const double* src = values.data() + e * per;
            if (un->is_sampler()) {
                l.sampler_units[size_t(un->sampler_slot) + elem + e] = static_cast<int32_t>(src[0]);
                continue;
            }
            const uint64_t base = uint64_t(un->offset) + (elem + e) * un->array_stride;
            for (uint32_t col = 0; col < cols; ++col) {
                for (uint32_t r = 0; r < rows; ++r) {
                    double x = transpose ? src[r * cols + col] : src[col * rows + r];
                    uint32_t bits;
                    if (is_bool)
                        bits = x != 0.0 ? 1u : 0u;
                    else if (is_int)
                        bits = static_cast<uint32_t>(static_cast<int32_t>(x));
                    else if (is_uint)
                        bits = static_cast<uint32_t>(x);
                    else
                        bits = gcs::f32_bits(static_cast<float>(x));
                    uint64_t off = base + col * un->matrix_stride + r * 4;
                    if (off + 4 > l.uniforms.size()) bad("uniform outside the default block");
                    std::memcpy(l.uniforms.data() + off, &bits, 4);
                }
            }
        }
        l.dirty = true;
    }

    // glUniform{1,2,3,4}{f,i,ui}[v] and glUniformMatrix{2,3,4}[x{2,3,4}]fv.
    void gl_uniform(const Call& call) {
        const std::string& n = call.name();
        // Parse the name: glUniform<N><type>[v] or glUniformMatrix<C>[x<R>]fv.
        size_t p = std::string("glUniform").size();
        if (n.compare(p, 6, "Matrix") == 0) {
            p += 6;
            uint32_t cols = uint32_t(n[p] - '0'), rows = cols;
            if (n[p + 1] == 'x') rows = uint32_t(n[p + 2] - '0');
            std::vector<double> vals;
            for (float x : floats(3)) vals.push_back(x);
            bool transpose = i(2) != 0;
            set_uniform(UKind::Matrix, cols, rows, i(0), uint64_t(std::max<int64_t>(0, i(1))), vals,
                        transpose);
            return;
        }
        uint32_t comps = uint32_t(n[p] - '0');
        std::string suffix = n.substr(p + 1);
        bool vec = !suffix.empty() && suffix.back() == 'v';
        if (vec) suffix.pop_back();
        UKind kind = suffix == "f" ? UKind::Float : suffix == "i" ? UKind::Int : UKind::UInt;
        std::vector<double> vals;
        uint64_t count = 1;
        if (vec) {
            count = uint64_t(std::max<int64_t>(0, i(1)));
            const Value& a = v(2);
            if (a.kind() == Value::Kind::Array) {
                for (const auto& e : a.elems()) vals.push_back(e.to_double());
            } else {
                vals.push_back(a.to_double());
            }
        } else {
            for (uint32_t k = 0; k < comps; ++k) vals.push_back(v(1 + k).to_double());
        }
        set_uniform(kind, 1, comps, i(0), count, vals, false);
    }

    // ---- vertex attributes --------------------------------------------

    VertexAttrib* attrib(Context& c, size_t arg) {
        uint32_t idx = u(arg);
        if (idx >= gcs::kMaxAttribs) {
            gl_error("attribute index out of range");
            return nullptr;
        }
        return &c.attribs[idx];
    }

    void gl_enable_attrib(const Call& call) {
        Context* c = need_ctx();
        if (!c) return;
        if (VertexAttrib* a = attrib(*c, 0))
            a->enabled = call.name() == "glEnableVertexAttribArray";
    }

    void gl_vertex_attrib_pointer(const Call& call) {
        Context* c = need_ctx();
        if (!c) return;
        VertexAttrib* a = attrib(*c, 0);
        if (!a) return;
        const bool integer = call.name() == "glVertexAttribIPointer";
        a->size = u(1);
        a->type = u(2);
        a->integer = integer;
        a->normalized = integer ? false : i(3) != 0;
        a->stride = u(integer ? 3 : 4);
        const Value& ptr = v(integer ? 4 : 5);
        if (a->size < 1 || a->size > 4) return gl_error("bad size");
        if (!gl_type_bytes(a->type) || a->type == GL_FIXED)
            return unsupported(fmt::format("vertex attribute type 0x{:x}", a->type));
        if (ptr.kind() == Value::Kind::Blob) {
            a->client = true;
            a->data = std::make_shared<std::string>(ptr.bytes());
            a->buffer = 0;
            a->offset = 0;
        } else {
            a->client = false;
            a->data.reset();
            a->buffer = c->array_buffer;
            a->offset = ptr.to_uint();
            if (!a->buffer && a->offset)
                unsupported("a vertex array in user memory that the trace did not capture");
        }
    }

    void gl_vertex_attrib(const Call& call) {
        Context* c = need_ctx();
        if (!c) return;
        VertexAttrib* a = attrib(*c, 0);
        if (!a) return;
        const std::string& n = call.name();  // glVertexAttrib<N>f[v]
        uint32_t comps = uint32_t(n[std::string("glVertexAttrib").size()] - '0');
        std::vector<float> vals;
        if (n.back() == 'v') {
            vals = floats(1);
        } else {
            for (uint32_t k = 0; k < comps; ++k) vals.push_back(f(1 + k));
        }
        std::array<float, 4> x{0, 0, 0, 1};
        for (uint32_t k = 0; k < comps && k < vals.size(); ++k) x[k] = vals[k];
        for (int k = 0; k < 4; ++k) a->current[size_t(k)] = gcs::f32_bits(x[size_t(k)]);
    }

    // ---- fixed-function state -----------------------------------------

    void gl_enable(const Call& call) {
        Context* c = need_ctx();
        if (!c) return;
        bool on = call.name() == "glEnable";
        FixedState& s = c->st;
        switch (u(0)) {
            case GL_BLEND:
                s.blend = on;
                break;
            case GL_CULL_FACE:
                s.cull = on;
                break;
            case GL_DEPTH_TEST:
                s.depth_test = on;
                break;
            case GL_DITHER:
                s.dither = on;
                break;
            case GL_POLYGON_OFFSET_FILL:
                s.poly_offset = on;
                break;
            case GL_SAMPLE_ALPHA_TO_COVERAGE:
                s.alpha_to_coverage = on;
                break;
            case GL_SAMPLE_COVERAGE:
                s.sample_coverage = on;
                break;
            case GL_SCISSOR_TEST:
                s.scissor = on;
                break;
            case GL_STENCIL_TEST:
                s.stencil_test = on;
                break;
            case GL_RASTERIZER_DISCARD:
                s.rasterizer_discard = on;
                break;
            case GL_PRIMITIVE_RESTART_FIXED_INDEX:
                s.primitive_restart = on;
                break;
            case 0x8DB9 /* GL_FRAMEBUFFER_SRGB */:
                s.framebuffer_srgb = on;
                break;
            case 0x809D /* GL_MULTISAMPLE */:
                s.multisample = on;
                break;
            default:
                unsupported(fmt::format("capability 0x{:x}", u(0)));
        }
    }

    void gl_viewport(const Call& call) {
        Context* c = need_ctx();
        if (!c) return;
        int64_t x = i(0), y = i(1), w = i(2), h = i(3);
        // apitrace records the drawable's size at eglMakeCurrent as a fake
        // glViewport: that is how the window surface's size reaches us.
        if ((call.flags & Call::Fake) && make_current_call != UINT64_MAX &&
            call.no > make_current_call && call.no <= make_current_call + 4) {
            auto it = surfaces.find(c->draw_surface);
            if (it != surfaces.end() && w > 0 && h > 0)
                size_surface(it->second, uint32_t(w), uint32_t(h));
        }
        if (w < 0 || h < 0) return gl_error("negative size");
        c->st.vp_x = int32_t(x);
        c->st.vp_y = int32_t(y);
        c->st.vp_w = int32_t(w);
        c->st.vp_h = int32_t(h);
    }

    void gl_scissor(const Call&) {
        Context* c = need_ctx();
        if (!c) return;
        if (i(2) < 0 || i(3) < 0) return gl_error("negative size");
        c->st.sc_x = int32_t(i(0));
        c->st.sc_y = int32_t(i(1));
        c->st.sc_w = int32_t(i(2));
        c->st.sc_h = int32_t(i(3));
    }

    void gl_depth_range(const Call&) {
        if (Context* c = need_ctx()) {
            c->st.depth_near = std::clamp(f(0), 0.0f, 1.0f);
            c->st.depth_far = std::clamp(f(1), 0.0f, 1.0f);
        }
    }
    void gl_cull_face(const Call&) {
        if (Context* c = need_ctx()) c->st.cull_face = u(0);
    }
    void gl_front_face(const Call&) {
        if (Context* c = need_ctx()) c->st.front_face = u(0);
    }
    void gl_polygon_offset(const Call&) {
        if (Context* c = need_ctx()) {
            c->st.po_factor = f(0);
            c->st.po_units = f(1);
        }
    }
    void gl_line_width(const Call&) {
        if (Context* c = need_ctx()) {
            if (f(0) <= 0) return gl_error("line width <= 0");
            c->st.line_width = f(0);
        }
    }
    // glDrawBuffer(buf) / glDrawBuffers(1, {buf}) (desktop GL; ES 3.0):
    // GL_NONE turns colour writes off, as a depth-only framebuffer object
    // asks; one colour buffer is all the ROP has.
    void gl_draw_buffer(const Call& call) {
        Context* c = need_ctx();
        if (!c) return;
        std::vector<int64_t> bufs;
        if (call.name() == "glDrawBuffers") {
            bufs = ints(1);
            if (bufs.size() > gcs::kMaxColorTargets)
                return unsupported(fmt::format("{} draw buffers (the ROP has {} colour targets)",
                                               bufs.size(), gcs::kMaxColorTargets));
            // Output k goes to GL_COLOR_ATTACHMENTk or nowhere: the ROP's
            // targets follow the outputs one to one.
            for (size_t k = 1; k < bufs.size(); ++k)
                if (bufs[k] != GL_NONE && bufs[k] != int64_t(GL_COLOR_ATTACHMENT0 + k))
                    return unsupported(fmt::format(
                        "draw buffer {} = 0x{:x} (only GL_COLOR_ATTACHMENT{} or GL_NONE)", k,
                        bufs[k], k));
            if (c->framebuffer) {
                auto& more = c->framebuffers[c->framebuffer].draw_more;
                for (size_t k = 1; k < gcs::kMaxColorTargets; ++k)
                    more[k - 1] = k < bufs.size() && bufs[k] != GL_NONE;
            } else if (bufs.size() > 1) {
                return unsupported("several draw buffers on the default framebuffer");
            }
            rts.reset();
        } else {
            bufs.push_back(i(0));
        }
        const uint32_t b = bufs.empty() ? GL_NONE : uint32_t(bufs[0]);
        bool& none =
            c->framebuffer ? c->framebuffers[c->framebuffer].draw_none : c->default_draw_none;
        if (b == GL_NONE)
            none = true;
        else if (b == GL_BACK || b == GL_FRONT || b == GL_COLOR_ATTACHMENT0 ||
                 b == 0x0402 /* GL_BACK_LEFT */ || b == 0x0400 /* GL_FRONT_LEFT */)
            none = false;
        else
            unsupported(fmt::format("draw buffer 0x{:x}", b));
    }

    // glClipControl(origin, depth) (GL 4.5, EXT_clip_control).
    void gl_clip_control(const Call&) {
        Context* c = need_ctx();
        if (!c) return;
        constexpr uint32_t kLowerLeft = 0x8CA1, kUpperLeft = 0x8CA2, kNegOneToOne = 0x935E,
                           kZeroToOne = 0x935F;
        const uint32_t origin = u(0), depth = u(1);
        if ((origin != kLowerLeft && origin != kUpperLeft) ||
            (depth != kNegOneToOne && depth != kZeroToOne))
            return gl_error("bad clip control");
        if (origin == kUpperLeft) return unsupported("glClipControl with GL_UPPER_LEFT origin");
        c->st.clip_zero_to_one = depth == kZeroToOne;
    }

    void gl_depth_func(const Call&) {
        if (Context* c = need_ctx()) c->st.depth_func = u(0);
    }
    void gl_depth_mask(const Call&) {
        if (Context* c = need_ctx()) c->st.depth_mask = i(0) != 0;
    }
    void gl_color_mask(const Call&) {
        if (Context* c = need_ctx())
            c->st.color_mask =
                (i(0) ? 1u : 0u) | (i(1) ? 2u : 0u) | (i(2) ? 4u : 0u) | (i(3) ? 8u : 0u);
    }
    void gl_blend_func(const Call& call) {
        Context* c = need_ctx();
        if (!c) return;
        if (call.name() == "glBlendFunc") {
            c->st.src_rgb = c->st.src_a = u(0);
            c->st.dst_rgb = c->st.dst_a = u(1);
        } else {
            c->st.src_rgb = u(0);
            c->st.dst_rgb = u(1);
            c->st.src_a = u(2);
            c->st.dst_a = u(3);
        }
    }
    void gl_blend_equation(const Call& call) {
        Context* c = need_ctx();
        if (!c) return;
        if (call.name() == "glBlendEquation") {
            c->st.eq_rgb = c->st.eq_a = u(0);
        } else {
            c->st.eq_rgb = u(0);
            c->st.eq_a = u(1);
        }
    }
    void gl_blend_color(const Call&) {
        if (Context* c = need_ctx()) c->st.blend_color = {f(0), f(1), f(2), f(3)};
    }
    void gl_sample_coverage(const Call&) {
        if (Context* c = need_ctx()) {
            c->st.sample_coverage_value = std::clamp(f(0), 0.0f, 1.0f);
            c->st.sample_coverage_invert = i(1) != 0;
        }
    }

    void stencil_apply(Context& c, uint32_t face,
                       const std::function<void(FixedState::StencilFace&)>& fn) {
        if (face == GL_FRONT || face == GL_FRONT_AND_BACK) fn(c.st.front);
        if (face == GL_BACK || face == GL_FRONT_AND_BACK) fn(c.st.back);
    }
    void gl_stencil_func(const Call& call) {
        Context* c = need_ctx();
        if (!c) return;
        const bool sep = call.name() == "glStencilFuncSeparate";
        const size_t o = sep ? 1 : 0;
        uint32_t func = u(o), ref = u(o + 1), mask = u(o + 2);
        stencil_apply(*c, sep ? u(0) : GL_FRONT_AND_BACK, [&](auto& s) {
            s.func = func;
            s.ref = ref;
            s.value_mask = mask;
        });
    }
    void gl_stencil_op(const Call& call) {
        Context* c = need_ctx();
        if (!c) return;
        const bool sep = call.name() == "glStencilOpSeparate";
        const size_t o = sep ? 1 : 0;
        uint32_t a = u(o), b = u(o + 1), d = u(o + 2);
        stencil_apply(*c, sep ? u(0) : GL_FRONT_AND_BACK, [&](auto& s) {
            s.fail = a;
            s.zfail = b;
            s.zpass = d;
        });
    }
    void gl_stencil_mask(const Call& call) {
        Context* c = need_ctx();
        if (!c) return;
        const bool sep = call.name() == "glStencilMaskSeparate";
        uint32_t m = u(sep ? 1 : 0);
        stencil_apply(*c, sep ? u(0) : GL_FRONT_AND_BACK, [&](auto& s) { s.write_mask = m; });
    }
    void gl_clear_color(const Call&) {
        if (Context* c = need_ctx()) c->st.clear_color = {f(0), f(1), f(2), f(3)};
    }
    void gl_clear_depth(const Call&) {
        if (Context* c = need_ctx()) c->st.clear_depth = std::clamp(f(0), 0.0f, 1.0f);
    }
    void gl_clear_stencil(const Call&) {
        if (Context* c = need_ctx()) c->st.clear_stencil = int32_t(i(0));
    }

    // ---- registers -----------------------------------------------------

    void fixed_registers(const Context& c, gcs::RegisterFile& r) const {
        using namespace gcs;
        const FixedState& s = c.st;
        r[REG_VIEWPORT_X] = uint32_t(s.vp_x);
        r[REG_VIEWPORT_Y] = uint32_t(s.vp_y);
        r[REG_VIEWPORT_W] = uint32_t(s.vp_w);
        r[REG_VIEWPORT_H] = uint32_t(s.vp_h);
        r[REG_DEPTH_NEAR] = f32_bits(s.depth_near);
        r[REG_DEPTH_FAR] = f32_bits(s.depth_far);
        r[REG_SCISSOR_ENABLE] = s.scissor;
        r[REG_SCISSOR_X] = uint32_t(s.sc_x);
        r[REG_SCISSOR_Y] = uint32_t(s.sc_y);
        r[REG_SCISSOR_W] = uint32_t(s.sc_w);
        r[REG_SCISSOR_H] = uint32_t(s.sc_h);
        r[REG_CULL_ENABLE] = s.cull;
        r[REG_CULL_FACE] = s.cull_face;
        r[REG_FRONT_FACE] = s.front_face;
        r[REG_POLY_OFFSET_ENABLE] = s.poly_offset;
        r[REG_POLY_OFFSET_FACTOR] = f32_bits(s.po_factor);
        r[REG_POLY_OFFSET_UNITS] = f32_bits(s.po_units);
        r[REG_LINE_WIDTH] = f32_bits(s.line_width);
        r[REG_DEPTH_TEST_ENABLE] = s.depth_test;
        r[REG_DEPTH_FUNC] = s.depth_func;
        r[REG_DEPTH_WRITE] = s.depth_mask;
        r[REG_STENCIL_TEST_ENABLE] = s.stencil_test;
        auto face = [&](const FixedState::StencilFace& fc, uint32_t first) {
            r[first + 0] = fc.func;
            r[first + 1] = fc.ref;
            r[first + 2] = fc.value_mask;
            r[first + 3] = fc.write_mask;
            r[first + 4] = fc.fail;
            r[first + 5] = fc.zfail;
            r[first + 6] = fc.zpass;
        };
        face(s.front, REG_STENCIL_FRONT_FUNC);
        face(s.back, REG_STENCIL_BACK_FUNC);
        r[REG_BLEND_ENABLE] = s.blend;
        r[REG_BLEND_SRC_RGB] = s.src_rgb;
        r[REG_BLEND_DST_RGB] = s.dst_rgb;
        r[REG_BLEND_SRC_ALPHA] = s.src_a;
        r[REG_BLEND_DST_ALPHA] = s.dst_a;
        r[REG_BLEND_EQ_RGB] = s.eq_rgb;
        r[REG_BLEND_EQ_ALPHA] = s.eq_a;
        r[REG_BLEND_COLOR_R] = f32_bits(s.blend_color[0]);
        r[REG_BLEND_COLOR_G] = f32_bits(s.blend_color[1]);
        r[REG_BLEND_COLOR_B] = f32_bits(s.blend_color[2]);
        r[REG_BLEND_COLOR_A] = f32_bits(s.blend_color[3]);
        // No draw buffer: no colour writes (the ROP has one colour target).
        r[REG_COLOR_MASK] = draw_none(c) ? 0u : s.color_mask;
        r[REG_DITHER_ENABLE] = s.dither;
        r[REG_ALPHA_TO_COVERAGE] = s.alpha_to_coverage;
        r[REG_SAMPLE_COVERAGE_ENABLE] = s.sample_coverage;
        r[REG_SAMPLE_COVERAGE_VALUE] = f32_bits(s.sample_coverage_value);
        r[REG_SAMPLE_COVERAGE_INVERT] = s.sample_coverage_invert;
        r[REG_RASTERIZER_DISCARD] = s.rasterizer_discard;
        r[REG_PRIMITIVE_RESTART] = s.primitive_restart;
        r[REG_CLIP_DEPTH_ZERO_TO_ONE] = s.clip_zero_to_one;
        r[REG_FRAMEBUFFER_SRGB] = s.framebuffer_srgb;
    }

    void flush_registers(const gcs::RegisterFile& want) {
        uint32_t k = 0;
        while (k < gcs::kNumRegs) {
            if (want[k] == regs[k]) {
                ++k;
                continue;
            }
            uint32_t start = k;
            gcs::SetRegsPkt p;
            p.first = start;
            // Runs with short gaps go in one packet.
            while (k < gcs::kNumRegs &&
                   (want[k] != regs[k] || (k + 1 < gcs::kNumRegs && want[k + 1] != regs[k + 1]))) {
                if (want[k] != regs[k]) ++frame.state_changes;
                p.values.push_back(want[k]);
                regs[k] = want[k];
                ++k;
            }
            emit(std::move(p));
        }
    }

    // Everything a draw or clear needs that is not in its own packet.
    bool prepare_state(Context& c, bool draw, Linked* linked, uint32_t max_vertex) {
        if (!emit_render_targets(c)) return false;
        if (draw && rts && std::max(rts->color.samples, rts->depth.samples) > 1) {
            // Multisample rasterization modes the model does not implement:
            // drawing as if they were off would be silently wrong.
            const char* why = !c.st.multisample
                                  ? "drawing into a multisample target with GL_MULTISAMPLE disabled"
                              : c.st.alpha_to_coverage || c.st.sample_coverage
                                  ? "alpha-to-coverage or sample coverage on a multisample target"
                                  : nullptr;
            if (why) {
                unsupported(why);
                return false;
            }
        }
        gcs::RegisterFile want = regs;
        fixed_registers(c, want);
        if (draw) {
            using namespace gcs;
            want[REG_PROGRAM] = linked->gpu_id;
            if (linked->dirty || !linked->uniform_address) {
                if (!linked->uniforms.empty()) {
                    linked->uniform_address = alloc_transient(linked->uniforms.size());
                    emit(WriteMemPkt{linked->uniform_address, Client::Uniform, linked->uniforms});
                }
                linked->dirty = false;
            }
            want[REG_UNIFORM_ADDR_LO] = uint32_t(linked->uniform_address);
            want[REG_UNIFORM_ADDR_HI] = uint32_t(linked->uniform_address >> 32);
            want[REG_UNIFORM_SIZE] = uint32_t(linked->uniforms.size());
            uint32_t mask = 0;
            for (uint32_t a = 0; a < kMaxAttribs; ++a) {
                VertexAttrib& at = c.attribs[a];
                if (!at.enabled) {
                    for (uint32_t k = 0; k < 4; ++k)
                        want[attrib_reg(a, AttribReg(ATTRIB_CONST_X + k))] = at.current[k];
                    continue;
                }
                uint64_t addr = 0;
                const uint32_t elem = gl_type_bytes(at.type) * at.size;
                const uint32_t stride = at.stride ? at.stride : elem;
                if (at.client) {
                    if (!at.data) bad("client array without data");
                    addr = alloc_transient(std::max<size_t>(at.data->size(), 1));
                    emit(WriteMemPkt{addr, Client::Vertex,
                                     std::vector<uint8_t>(at.data->begin(), at.data->end())});
                    // Drawing more vertices than apitrace captured would read past the data.
                    if (max_vertex != UINT32_MAX &&
                        uint64_t(max_vertex) * stride + elem > at.data->size())
                        bad(fmt::format(
                            "attribute {} needs {} bytes of user memory but the trace holds {}", a,
                            uint64_t(max_vertex) * stride + elem, at.data->size()));
                } else {
                    auto it = c.share->buffers.find(at.buffer);
                    if (at.buffer == 0 || it == c.share->buffers.end() || !it->second.address) {
                        gl_error(fmt::format("attribute {} enabled without a buffer", a));
                        return false;
                    }
                    addr = it->second.address + at.offset;
                }
                mask |= 1u << a;
                want[attrib_reg(a, ATTRIB_ADDR_LO)] = uint32_t(addr);
                want[attrib_reg(a, ATTRIB_ADDR_HI)] = uint32_t(addr >> 32);
                want[attrib_reg(a, ATTRIB_FORMAT)] = (at.type & 0xffff) | (at.size << 16) |
                                                     (at.normalized ? 1u << 19 : 0) |
                                                     (at.integer ? 1u << 20 : 0);
                want[attrib_reg(a, ATTRIB_STRIDE)] = stride;
                want[attrib_reg(a, ATTRIB_DIVISOR)] = at.divisor;
            }
            want[REG_ATTRIB_ENABLE_MASK] = mask;
            want[REG_PATCH_VERTICES] = c.patch_vertices;
            for (uint32_t b = 0; b < kMaxUniformBlocks; ++b) {
                uint64_t addr = 0, size = 0;
                if (b < linked->block_bindings.size()) {
                    const UniformBinding& ub = c.uniform_bindings[linked->block_bindings[b]];
                    auto it = c.share->buffers.find(ub.buffer);
                    if (ub.buffer && it != c.share->buffers.end() && it->second.address &&
                        ub.offset < it->second.size) {
                        addr = it->second.address + ub.offset;
                        size = std::min(ub.size ? ub.size : it->second.size - ub.offset,
                                        it->second.size - ub.offset);
                    } else {
                        gl_error(fmt::format("uniform block {} has no buffer bound",
                                             linked->iface.blocks[b].name));
                    }
                }
                want[ubo_reg(b, UBO_ADDR_LO)] = uint32_t(addr);
                want[ubo_reg(b, UBO_ADDR_HI)] = uint32_t(addr >> 32);
                want[ubo_reg(b, UBO_SIZE)] = uint32_t(size);
            }
            bind_textures(c, *linked);
        }
        flush_registers(want);
        return true;
    }

    void bind_textures(Context& c, const Linked& l) {
        if (slot_desc.size() < l.iface.num_sampler_slots) {
            slot_desc.resize(l.iface.num_sampler_slots);
            slot_valid.resize(l.iface.num_sampler_slots, false);
        }
        for (const auto& un : l.iface.uniforms) {
            if (!un.is_sampler()) continue;
            const bool cube = un.gl_type == GL_SAMPLER_CUBE,
                       ms = un.gl_type == GL_SAMPLER_2D_MULTISAMPLE;
            if (!cube && !ms && un.gl_type != GL_SAMPLER_2D && un.gl_type != GL_SAMPLER_2D_SHADOW)
                unsupported(fmt::format("sampler type {} of uniform {}",
                                        shader::gl_type_name(un.gl_type), un.name));
            const int which = cube ? 1 : ms ? 2 : 0;
            const uint32_t target = cube ? GL_TEXTURE_CUBE_MAP
                                    : ms ? GL_TEXTURE_2D_MULTISAMPLE
                                         : GL_TEXTURE_2D;
            for (uint32_t e = 0; e < un.array_size; ++e) {
                uint32_t slot = uint32_t(un.sampler_slot) + e;
                int32_t unit = l.sampler_units[slot];
                gcs::TextureDesc d;
                if (unit >= 0 && uint32_t(unit) < kMaxTextureUnits) {
                    uint32_t n = c.tex[size_t(unit)][size_t(which)];
                    const Texture* t = n ? &c.share->textures[n] : &default_texture(c, which);
                    const uint32_t so = c.sampler_objects[size_t(unit)];
                    if (so && c.share->samplers.count(so)) {
                        // The sampler object's state, with the texture's images.
                        Texture with = *t;
                        const Sampler& sm = c.share->samplers.at(so);
                        with.min_filter = sm.min_filter;
                        with.mag_filter = sm.mag_filter;
                        with.wrap_s = sm.wrap_s;
                        with.wrap_t = sm.wrap_t;
                        with.wrap_r = sm.wrap_r;
                        with.max_anisotropy = sm.max_anisotropy;
                        with.min_lod = sm.min_lod;
                        with.max_lod = sm.max_lod;
                        with.compare_mode = sm.compare_mode;
                        with.compare_func = sm.compare_func;
                        d = texture_desc(with, target);
                    } else {
                        d = texture_desc(*t, target);
                    }
                }
                if (!slot_valid[slot] || !(slot_desc[slot] == d)) {
                    slot_desc[slot] = d;
                    slot_valid[slot] = true;
                    ++frame.texture_binds;
                    emit(gcs::TexturePkt{slot, d});
                }
            }
        }
    }

    // ---- draws and clears ----------------------------------------------

    void gl_clear(const Call& call) {
        Context* c = need_ctx();
        if (!c) return;
        uint32_t mask = u(0);
        if (mask & ~(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT | GL_STENCIL_BUFFER_BIT))
            return gl_error("bad clear mask");
        if (!prepare_state(*c, false, nullptr, 0)) return;
        ++frame.clears;
        gcs::ClearPkt p;
        p.call_no = call.no;
        p.mask = mask;
        p.color = c->st.clear_color;
        p.depth = c->st.clear_depth;
        p.stencil = uint32_t(c->st.clear_stencil);
        emit(std::move(p));
    }

    Linked* draw_program(Context& c) {
        if (!c.program) {
            gl_error("draw without a program");
            return nullptr;
        }
        Program* p = program(c, c.program);
        if (!p || !p->linked) {
            gl_error("draw with an unlinked program");
            return nullptr;
        }
        return p->linked.get();
    }

    void count_draw(uint32_t mode, uint64_t n, uint32_t instances) {
        ++frame.draws;
        frame.vertices += n * instances;
        // Patches are the primitives a GL_PATCHES draw submits.
        const Context* c = ctx();
        frame.primitives +=
            (mode == GL_PATCHES ? (c ? n / c->patch_vertices : 0) : primitives_for(mode, n)) *
            instances;
    }

    void gl_draw_arrays(const Call& call) {
        Context* c = need_ctx();
        if (!c) return;
        uint32_t mode = u(0);
        int64_t first = i(1), count = i(2);
        uint32_t inst = call.name() == "glDrawArraysInstanced" ? u(3) : 1;
        if (mode > GL_TRIANGLE_FAN && mode != GL_PATCHES)
            return unsupported(fmt::format("primitive mode 0x{:x}", mode));
        if (first < 0 || count < 0) return gl_error("negative first or count");
        if (count == 0 || inst == 0) return;
        Linked* l = draw_program(*c);
        if (!l) return;
        if ((mode == GL_PATCHES) != l->tessellated)
            return gl_error("GL_PATCHES needs tessellation shaders, and they need GL_PATCHES");
        if (!prepare_state(*c, true, l, uint32_t(first + count - 1))) return;
        count_draw(mode, uint64_t(count), inst);
        gcs::DrawPkt p;
        p.call_no = call.no;
        p.mode = mode;
        p.first = uint32_t(first);
        p.count = uint32_t(count);
        p.instances = inst;
        emit(std::move(p));
    }

    void gl_draw_elements(const Call& call) {
        Context* c = need_ctx();
        if (!c) return;
        uint32_t mode = u(0);
        int64_t count = i(1);
        uint32_t type = u(2);
        uint32_t inst = call.name() == "glDrawElementsInstanced" ? u(4) : 1;
        if (mode > GL_TRIANGLE_FAN && mode != GL_PATCHES)
            return unsupported(fmt::format("primitive mode 0x{:x}", mode));
        if (count < 0) return gl_error("negative count");
        uint8_t isize = type == GL_UNSIGNED_BYTE    ? 1
                        : type == GL_UNSIGNED_SHORT ? 2
                        : type == GL_UNSIGNED_INT   ? 4
                                                    : 0;
        if (!isize) return gl_error("bad index type");
        if (count == 0 || inst == 0) return;
        Linked* l = draw_program(*c);
        if (!l) return;
        if ((mode == GL_PATCHES) != l->tessellated)
            return gl_error("GL_PATCHES needs tessellation shaders, and they need GL_PATCHES");
        const Value& idx = v(3);
        uint64_t addr = 0;
        uint32_t max_index = 0;
        const uint8_t* index_bytes = nullptr;
        const uint64_t nbytes = uint64_t(count) * isize;
        if (c->element_buffer) {
            auto it = c->share->buffers.find(c->element_buffer);
            if (it == c->share->buffers.end() || !it->second.address)
                return gl_error("element buffer without storage");
            uint64_t off = idx.to_uint();
            if (off + nbytes > it->second.size)
                return gl_error("indices past the end of the buffer");
            addr = it->second.address + off;
            index_bytes = it->second.mirror.data() + off;
        } else {
            if (idx.kind() != Value::Kind::Blob)
                return unsupported("indices in user memory that the trace did not capture");
            if (idx.bytes().size() < nbytes) bad("index blob smaller than count");
            addr = alloc_transient(nbytes);
            emit(gcs::WriteMemPkt{addr, Client::Index,
                                  std::vector<uint8_t>(idx.blob_span().begin(),
                                                       idx.blob_span().begin() + long(nbytes))});
            index_bytes = idx.blob_span().data();
        }
        for (int64_t k = 0; k < count; ++k) {
            uint32_t x = isize == 1   ? index_bytes[k]
                         : isize == 2 ? uint32_t(reinterpret_cast<const uint16_t*>(index_bytes)[k])
                                      : reinterpret_cast<const uint32_t*>(index_bytes)[k];
            max_index = std::max(max_index, x);
        }
        if (!prepare_state(*c, true, l, max_index)) return;
        count_draw(mode, uint64_t(count), inst);
        gcs::DrawPkt p;
        p.call_no = call.no;
        p.mode = mode;
        p.count = uint32_t(count);
        p.instances = inst;
        p.index_size = isize;
        p.index_address = addr;
        emit(std::move(p));
    }

    // ---- dispatch ------------------------------------------------------

    void register_handlers() {
        auto& h = handlers;
        h["eglBindAPI"] = &Impl::egl_bind_api;
        h["eglCreateWindowSurface"] = &Impl::egl_create_window_surface;
        h["eglChooseConfig"] = &Impl::egl_choose_config;
        h["glXChooseFBConfig"] = &Impl::glx_choose_config;
        h["glXChooseVisual"] = &Impl::glx_choose_config;
        h["eglCreatePlatformWindowSurface"] = &Impl::egl_create_window_surface;
        h["eglCreatePlatformWindowSurfaceEXT"] = &Impl::egl_create_window_surface;
        h["eglCreatePbufferSurface"] = &Impl::egl_create_pbuffer_surface;
        h["eglDestroySurface"] = &Impl::egl_destroy_surface;
        h["eglCreateContext"] = &Impl::egl_create_context;
        h["eglDestroyContext"] = &Impl::egl_destroy_context;
        h["eglMakeCurrent"] = &Impl::egl_make_current;
        h["eglSwapBuffers"] = &Impl::egl_swap_buffers;
        h["glXSwapBuffers"] = &Impl::egl_swap_buffers;
        h["glXCreateContext"] = &Impl::glx_create_context;
        h["glXCreateNewContext"] = &Impl::glx_create_context;
        h["glXCreateContextAttribsARB"] = &Impl::glx_create_context;
        h["glXMakeCurrent"] = &Impl::glx_make_current;
        h["glXMakeContextCurrent"] = &Impl::glx_make_current;
        h["glXDestroyContext"] = &Impl::egl_destroy_context;
        h["glGenBuffers"] = &Impl::gl_gen_buffers;
        h["glGenTextures"] = &Impl::gl_gen_textures;
        h["glGenRenderbuffers"] = &Impl::gl_gen_renderbuffers;
        h["glGenFramebuffers"] = &Impl::gl_gen_framebuffers;
        h["glDeleteBuffers"] = &Impl::gl_delete_buffers;
        h["glDeleteTextures"] = &Impl::gl_delete_textures;
        h["glDeleteRenderbuffers"] = &Impl::gl_delete_renderbuffers;
        h["glDeleteFramebuffers"] = &Impl::gl_delete_framebuffers;
        h["glBindBuffer"] = &Impl::gl_bind_buffer;
        h["glBufferData"] = &Impl::gl_buffer_data;
        h["glBufferSubData"] = &Impl::gl_buffer_sub_data;
        h["glMapBufferOES"] = &Impl::gl_map_buffer;
        h["glMapBufferRange"] = &Impl::gl_map_buffer;
        h["glMapBufferRangeEXT"] = &Impl::gl_map_buffer;
        h["glUnmapBufferOES"] = &Impl::gl_unmap_buffer;
        h["glUnmapBuffer"] = &Impl::gl_unmap_buffer;
        h["memcpy"] = &Impl::memcpy_call;
        h["glActiveTexture"] = &Impl::gl_active_texture;
        h["glBindTexture"] = &Impl::gl_bind_texture;
        for (const char* n :
             {"glTexParameteri", "glTexParameterf", "glTexParameteriv", "glTexParameterfv"})
            h[n] = &Impl::gl_tex_parameter;
        h["glTexImage2D"] = &Impl::gl_tex_image_2d;
        h["glTexSubImage2D"] = &Impl::gl_tex_sub_image_2d;
        h["glPixelStorei"] = &Impl::gl_pixel_store;
        h["glGenerateMipmap"] = &Impl::gl_generate_mipmap;
        h["glCopyTexImage2D"] = &Impl::gl_copy_tex_image_2d;
        h["glCopyTexSubImage2D"] = &Impl::gl_copy_tex_image_2d;
        h["glBindRenderbuffer"] = &Impl::gl_bind_renderbuffer;
        h["glRenderbufferStorage"] = &Impl::gl_renderbuffer_storage;
        h["glRenderbufferStorageMultisample"] = &Impl::gl_renderbuffer_storage;
        h["glBindFramebuffer"] = &Impl::gl_bind_framebuffer;
        h["glBlitFramebuffer"] = &Impl::gl_blit_framebuffer;
        h["glBindFragDataLocation"] = &Impl::gl_bind_frag_data_location;
        h["glBindFragDataLocationEXT"] = &Impl::gl_bind_frag_data_location;
        h["glTexImage2DMultisample"] = &Impl::gl_tex_image_2d_multisample;
        h["glTexStorage2DMultisample"] = &Impl::gl_tex_image_2d_multisample;
        h["glFramebufferTexture2D"] = &Impl::gl_framebuffer_texture_2d;
        h["glFramebufferRenderbuffer"] = &Impl::gl_framebuffer_renderbuffer;
        h["glCreateShader"] = &Impl::gl_create_shader;
        h["glShaderSource"] = &Impl::gl_shader_source;
        h["glCompileShader"] = &Impl::gl_compile_shader;
        h["glCreateProgram"] = &Impl::gl_create_program;
        h["glAttachShader"] = &Impl::gl_attach_shader;
        h["glDetachShader"] = &Impl::gl_detach_shader;
        h["glDeleteShader"] = &Impl::gl_delete_shader;
        h["glDeleteProgram"] = &Impl::gl_delete_program;
        h["glBindAttribLocation"] = &Impl::gl_bind_attrib_location;
        h["glLinkProgram"] = &Impl::gl_link_program;
        h["glUseProgram"] = &Impl::gl_use_program;
        h["glGetUniformLocation"] = &Impl::gl_get_uniform_location;
        h["glGetAttribLocation"] = &Impl::gl_get_attrib_location;
        for (const char* n :
             {"glUniform1f",          "glUniform2f",          "glUniform3f",
              "glUniform4f",          "glUniform1i",          "glUniform2i",
              "glUniform3i",          "glUniform4i",          "glUniform1fv",
              "glUniform2fv",         "glUniform3fv",         "glUniform4fv",
              "glUniform1iv",         "glUniform2iv",         "glUniform3iv",
              "glUniform4iv",         "glUniform1ui",         "glUniform2ui",
              "glUniform3ui",         "glUniform4ui",         "glUniform1uiv",
              "glUniform2uiv",        "glUniform3uiv",        "glUniform4uiv",
              "glUniformMatrix2fv",   "glUniformMatrix3fv",   "glUniformMatrix4fv",
              "glUniformMatrix2x3fv", "glUniformMatrix3x2fv", "glUniformMatrix2x4fv",
              "glUniformMatrix4x2fv", "glUniformMatrix3x4fv", "glUniformMatrix4x3fv"})
            h[n] = &Impl::gl_uniform;
        h["glEnableVertexAttribArray"] = &Impl::gl_enable_attrib;
        h["glDisableVertexAttribArray"] = &Impl::gl_enable_attrib;
        h["glVertexAttribPointer"] = &Impl::gl_vertex_attrib_pointer;
        h["glVertexAttribIPointer"] = &Impl::gl_vertex_attrib_pointer;
        for (const char* n :
             {"glVertexAttrib1f", "glVertexAttrib2f", "glVertexAttrib3f", "glVertexAttrib4f",
              "glVertexAttrib1fv", "glVertexAttrib2fv", "glVertexAttrib3fv", "glVertexAttrib4fv"})
            h[n] = &Impl::gl_vertex_attrib;
        h["glEnable"] = &Impl::gl_enable;
        h["glDisable"] = &Impl::gl_enable;
        h["glViewport"] = &Impl::gl_viewport;
        h["glScissor"] = &Impl::gl_scissor;
        h["glDepthRangef"] = &Impl::gl_depth_range;
        h["glCullFace"] = &Impl::gl_cull_face;
        h["glFrontFace"] = &Impl::gl_front_face;
        h["glPolygonOffset"] = &Impl::gl_polygon_offset;
        h["glLineWidth"] = &Impl::gl_line_width;
        h["glDepthFunc"] = &Impl::gl_depth_func;
        h["glClipControl"] = &Impl::gl_clip_control;
        h["glDrawBuffer"] = &Impl::gl_draw_buffer;
        h["glDrawBuffers"] = &Impl::gl_draw_buffer;
        h["glClipControlEXT"] = &Impl::gl_clip_control;
        h["glDepthMask"] = &Impl::gl_depth_mask;
        h["glColorMask"] = &Impl::gl_color_mask;
        h["glBlendFunc"] = &Impl::gl_blend_func;
        h["glBlendFuncSeparate"] = &Impl::gl_blend_func;
        h["glBlendEquation"] = &Impl::gl_blend_equation;
        h["glBlendEquationSeparate"] = &Impl::gl_blend_equation;
        h["glBlendColor"] = &Impl::gl_blend_color;
        h["glSampleCoverage"] = &Impl::gl_sample_coverage;
        h["glStencilFunc"] = &Impl::gl_stencil_func;
        h["glStencilFuncSeparate"] = &Impl::gl_stencil_func;
        h["glStencilOp"] = &Impl::gl_stencil_op;
        h["glStencilOpSeparate"] = &Impl::gl_stencil_op;
        h["glStencilMask"] = &Impl::gl_stencil_mask;
        h["glStencilMaskSeparate"] = &Impl::gl_stencil_mask;
        h["glClearColor"] = &Impl::gl_clear_color;
        h["glClearDepthf"] = &Impl::gl_clear_depth;
        h["glClearStencil"] = &Impl::gl_clear_stencil;
        h["glClear"] = &Impl::gl_clear;
        h["glDrawArrays"] = &Impl::gl_draw_arrays;
        h["glDrawElements"] = &Impl::gl_draw_elements;
        h["glDrawArraysInstanced"] = &Impl::gl_draw_arrays;
        h["glDrawElementsInstanced"] = &Impl::gl_draw_elements;
        h["glVertexAttribDivisor"] = &Impl::gl_vertex_attrib_divisor;
        h["glPatchParameteri"] = &Impl::gl_patch_parameter;
        h["glGenVertexArrays"] = &Impl::gl_gen_vertex_arrays;
        h["glBindVertexArray"] = &Impl::gl_bind_vertex_array;
        h["glDeleteVertexArrays"] = &Impl::gl_delete_vertex_arrays;
        h["glBindBufferBase"] = &Impl::gl_bind_buffer_range;
        h["glBindBufferRange"] = &Impl::gl_bind_buffer_range;
        h["glGetUniformBlockIndex"] = &Impl::gl_get_uniform_block_index;
        h["glUniformBlockBinding"] = &Impl::gl_uniform_block_binding;
        h["glGenSamplers"] = &Impl::gl_gen_samplers;
        h["glDeleteSamplers"] = &Impl::gl_delete_samplers;
        h["glBindSampler"] = &Impl::gl_bind_sampler;
        for (const char* n : {"glSamplerParameteri", "glSamplerParameterf", "glSamplerParameteriv",
                              "glSamplerParameterfv"})
            h[n] = &Impl::gl_sampler_parameter;
        h["glTexStorage2D"] = &Impl::gl_tex_storage_2d;
        h["glClearDepth"] = &Impl::gl_clear_depth;
        h["glDepthRange"] = &Impl::gl_depth_range;
    }

    void call(const Call& c) {
        cur = &c;
        ++stats.calls;
        if (frame.calls++ == 0) frame.first_call = c.no;
        frame.last_call = c.no;
        Handler hnd = nullptr;
        auto it = by_sig.find(c.sig);
        if (it != by_sig.end()) {
            hnd = it->second;
        } else {
            auto h = handlers.find(c.name());
            hnd = h != handlers.end() ? h->second : nullptr;
            by_sig[c.sig] = hnd;
        }
        if (hnd) {
            (this->*hnd)(c);
        } else if (!harmless(c.name())) {
            unsupported(fmt::format("{} is not implemented", c.name()));
        }
        cur = nullptr;
    }
};

GlDriver::GlDriver(gcs::PacketSink& sink, DriverOptions options)
    : impl_(std::make_unique<Impl>(sink, options)) {}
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
                         const std::function<void(uint32_t)>& on_frame) {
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
            on_frame(uint32_t(frames - 1));
        }
    }
    driver.finish();
    return driver.stats();
}

}  // namespace gpusim::driver
