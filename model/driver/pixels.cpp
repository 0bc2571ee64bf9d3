// Pixel rectangles (GL 2.1 §2.13, §3.6, §3.7 and §4.3), lowered as Mesa's
// state tracker lowers them: the raster position is state the driver
// computes; glBitmap, and glDrawPixels and glCopyPixels of colours and
// depths, upload (or copy) their image into a transient texture and draw a
// rectangle whose fragments take their groups from it, through the
// fixed-function fragment program and every per-fragment operation; the
// stencil indices (and a depth/stencil rectangle's depths), which go
// straight to the framebuffer, are written by the copy engine.

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstring>

#include "common/half.hpp"
#include "driver/driver.hpp"
#include "driver/fixed_function.hpp"

namespace gpusim::driver {

using shader::CompatAttrib;

namespace {

constexpr uint32_t kColorIndex = 0x1900, kStencilIndex = 0x1901, kDepthComponent = 0x1902;
constexpr uint32_t kBitmap = 0x1A00;
// glCopyPixels' types.
constexpr uint32_t kCopyColor = 0x1800, kCopyDepthType = 0x1801, kCopyStencilType = 0x1802;
constexpr uint32_t kDepthStencil = 0x84F9;
constexpr uint32_t kUInt248 = 0x84FA, kFloat32UInt248Rev = 0x8DAD;
constexpr uint32_t kUInt8888 = 0x8035, kUInt8888Rev = 0x8367;
constexpr uint32_t kFill = 0x1B02;

glm::vec4 clamp01(const std::array<float, 4>& v) {
    return glm::clamp(glm::vec4(v[0], v[1], v[2], v[3]), 0.0f, 1.0f);
}

// Group i of a depth or stencil image: GL 2.1 §3.6.4's conversion of an
// element to a depth value (Table 2.9's unsigned c / (2^b - 1), signed
// max(c / (2^(b-1) - 1), -1) as GL 4.6 §2.3.5 gives it, then clamped to
// [0, 1]), or to a stencil index (its integer value; a float's integer
// part), masked to the stencil buffer's 8 bits.
float depth_of(uint32_t type, const uint8_t* p, float scale, float bias) {
    auto signed_norm = [](double c, int bits) {
        return std::max(c / double((uint64_t(1) << (bits - 1)) - 1), -1.0);
    };
    double d = 0;
    switch (type) {
        case GL_UNSIGNED_BYTE:
            d = *p / 255.0;
            break;
        case GL_BYTE:
            d = signed_norm(int8_t(*p), 8);
            break;
        case GL_UNSIGNED_SHORT: {
            uint16_t v;
            std::memcpy(&v, p, 2);
            d = v / 65535.0;
            break;
        }
        case GL_SHORT: {
            int16_t v;
            std::memcpy(&v, p, 2);
            d = signed_norm(v, 16);
            break;
        }
        case GL_UNSIGNED_INT: {
            uint32_t v;
            std::memcpy(&v, p, 4);
            d = v / 4294967295.0;
            break;
        }
        case GL_INT: {
            int32_t v;
            std::memcpy(&v, p, 4);
            d = signed_norm(v, 32);
            break;
        }
        case GL_HALF_FLOAT: {
            uint16_t v;
            std::memcpy(&v, p, 2);
            d = half_to_float(v);
            break;
        }
        case GL_FLOAT:
        case kFloat32UInt248Rev: {
            float v;
            std::memcpy(&v, p, 4);
            d = v;
            break;
        }
        case kUInt248: {
            uint32_t v;
            std::memcpy(&v, p, 4);
            d = (v >> 8) / 16777215.0;
            break;
        }
    }
    // §3.6.5: "each depth component is multiplied by DEPTH_SCALE, added to
    // DEPTH_BIAS", then clamped (the final conversion).
    return float(std::clamp(d * scale + bias, 0.0, 1.0));
}

uint8_t stencil_of(uint32_t type, const uint8_t* p) {
    int64_t s = 0;
    switch (type) {
        case GL_UNSIGNED_BYTE:
            s = *p;
            break;
        case GL_BYTE:
            s = int8_t(*p);
            break;
        case GL_UNSIGNED_SHORT:
        case GL_SHORT: {
            uint16_t v;
            std::memcpy(&v, p, 2);
            s = type == GL_SHORT ? int16_t(v) : v;
            break;
        }
        case GL_UNSIGNED_INT:
        case GL_INT: {
            uint32_t v;
            std::memcpy(&v, p, 4);
            s = type == GL_INT ? int32_t(v) : v;
            break;
        }
        case GL_HALF_FLOAT:
        case GL_FLOAT: {
            float v;
            if (type == GL_FLOAT) {
                std::memcpy(&v, p, 4);
            } else {
                uint16_t h;
                std::memcpy(&h, p, 2);
                v = half_to_float(h);
            }
            s = std::isfinite(v) ? int64_t(std::trunc(v)) : 0;
            break;
        }
        case kUInt248: {
            uint32_t v;
            std::memcpy(&v, p, 4);
            s = v & 0xff;
            break;
        }
        case kFloat32UInt248Rev: {
            uint32_t v;
            std::memcpy(&v, p + 4, 4);
            s = v & 0xff;
            break;
        }
    }
    return uint8_t(uint64_t(s) & 0xff);
}

// Whether (format, type) may describe a glDrawPixels image (GL 2.1 §3.6.4
// and its errors; EXT_packed_depth_stencil's); empty when it may, else the
// GL error.
std::string pixel_format_error(uint32_t format, uint32_t type) {
    if (format == kStencilIndex || format == kDepthComponent) {
        if (type == kBitmap && format == kStencilIndex) return "";
        return client_pixel_bytes(format, type)
                   ? ""
                   : fmt::format("format 0x{:x} with type 0x{:x}", format, type);
    }
    if (format == kDepthStencil)
        return client_pixel_bytes(format, type)
                   ? ""
                   : fmt::format("GL_DEPTH_STENCIL with type 0x{:x}", type);
    if (type == kUInt248 || type == kFloat32UInt248Rev)
        return fmt::format("type 0x{:x} with format 0x{:x}", type, format);
    if (format == kColorIndex) return "";
    return client_format_known(format, type)
               ? ""
               : fmt::format("format 0x{:x} with type 0x{:x}", format, type);
}

// Where glDrawPixels and glCopyPixels put group (0, 0)'s corner: the raster
// position rounded to a whole pixel, as Mesa rounds it (its references are
// what the conformance runs compare with); GL 2.1 §3.6.4 places the groups
// from the raster position itself, which is the same for the whole window
// coordinates nearly every program gives.
glm::vec2 pixel_origin(const CompatState& s) {
    return {std::round(s.raster.window.x), std::round(s.raster.window.y)};
}

}  // namespace

// ---- The raster position ----------------------------------------------------

// glRasterPos{234}{sifd}[v] (GL 2.1 §2.13): the point is transformed as a
// vertex is, by the model-view and projection matrices; "if it is culled
// [by the clip volume or a client clip plane], then the raster position
// valid bit is cleared"; otherwise it takes the window coordinates the
// viewport and depth range give, and the colour, secondary colour and
// texture coordinates a vertex there would have.
void Driver::gl_raster_pos(GlCall& g) {
    Context* c = g.need_ctx();
    if (!c) return;
    const uint32_t n = uint32_t(g.entry[11] - '0');  // glRasterPos3f
    const std::vector<float> v = values(g, 0, n, g.entry.back() == 'v');
    glm::vec4 obj(0, 0, 0, 1);
    for (uint32_t i = 0; i < n && i < 4; ++i) obj[int(i)] = v[i];
    CompatState& s = c->compat;
    // What the driver computes is fixed-function vertex processing without
    // lighting or texture-coordinate generation.
    if (c->program || c->pipeline) {
        const Program* p = c->program ? program(g, *c, c->program) : nullptr;
        if (!p || program_stages(p).first)
            return g.unsupported(
                "glRasterPos with a vertex shader in use (the shader computes the raster "
                "position)");
    }
    if (s.lighting)
        return g.unsupported("glRasterPos with GL_LIGHTING on (the raster colour is lit)");
    for (const CompatState::Unit& u : s.units)
        if (u.texgen_on)
            return g.unsupported(
                "glRasterPos with texture coordinate generation on (it generates the raster "
                "texture coordinates)");
    CompatState::Raster& r = s.raster;
    const glm::vec4 eye = s.modelview.back() * obj;
    const glm::vec4 clip = s.projection.back() * eye;
    bool inside = std::abs(clip.x) <= clip.w && std::abs(clip.y) <= clip.w &&
                  std::abs(clip.z) <= clip.w && clip.w > 0;
    for (uint32_t i = 0; i < shader::kCompatClipPlanes; ++i)
        if ((c->st.clip_distances & (1u << i)) && glm::dot(s.clip_planes[i], eye) < 0)
            inside = false;
    if (!inside) {
        r.valid = false;
        return;
    }
    // GL 2.1 §2.11.1: the viewport and depth range transformation.
    const glm::vec3 ndc = glm::vec3(clip) / clip.w;
    const FixedState& st = c->st;
    const float n_ = st.depth_near, f_ = st.depth_far;
    r.window = {float(st.vp_x) + (ndc.x + 1) * float(st.vp_w) / 2,
                float(st.vp_y) + (ndc.y + 1) * float(st.vp_h) / 2,
                st.clip_zero_to_one ? n_ + (f_ - n_) * ndc.z : n_ + (f_ - n_) * (ndc.z + 1) / 2,
                clip.w};
    r.valid = true;
    r.color = clamp01(s.current[uint32_t(CompatAttrib::Color)]);
    r.secondary = clamp01(s.current[uint32_t(CompatAttrib::SecondaryColor)]);
    for (uint32_t u = 0; u < shader::kCompatTextureCoords; ++u) {
        const auto& t = s.current[uint32_t(CompatAttrib::TexCoord0) + u];
        r.texcoord[u] = s.texture[u].back() * glm::vec4(t[0], t[1], t[2], t[3]);
    }
    // The fog coordinate the fixed-function vertex program gives a vertex.
    r.distance =
        s.fog_coord_attrib ? s.current[uint32_t(CompatAttrib::FogCoord)][0] : std::abs(eye.z);
}

// glWindowPos{23}{sifd}[v] (GL 2.1 §2.13): the window coordinates given,
// z mapped by the depth range after clamping to [0, 1]; always valid; the
// colour and texture coordinates the current ones, untransformed; the
// distance the current fog coordinate if that is the fog source, else 0.
void Driver::gl_window_pos(GlCall& g) {
    Context* c = g.need_ctx();
    if (!c) return;
    const uint32_t n = uint32_t(g.entry[11] - '0');  // glWindowPos2i
    const std::vector<float> v = values(g, 0, n, g.entry.back() == 'v');
    CompatState& s = c->compat;
    CompatState::Raster& r = s.raster;
    const float z = n > 2 ? std::clamp(v[2], 0.0f, 1.0f) : 0.0f;
    r.window = {v[0], v[1], c->st.depth_near + z * (c->st.depth_far - c->st.depth_near), 1};
    r.valid = true;
    r.color = clamp01(s.current[uint32_t(CompatAttrib::Color)]);
    r.secondary = clamp01(s.current[uint32_t(CompatAttrib::SecondaryColor)]);
    for (uint32_t u = 0; u < shader::kCompatTextureCoords; ++u) {
        const auto& t = s.current[uint32_t(CompatAttrib::TexCoord0) + u];
        r.texcoord[u] = glm::vec4(t[0], t[1], t[2], t[3]);
    }
    r.distance = s.fog_coord_attrib ? s.current[uint32_t(CompatAttrib::FogCoord)][0] : 0.0f;
}

void Driver::gl_pixel_zoom(GlCall& g) {
    Context* c = g.need_ctx();
    if (!c) return;
    c->compat.zoom_x = g.f(0);
    c->compat.zoom_y = g.f(1);
}

// ---- Images and the rectangle they are drawn as -----------------------------

gcs::SurfaceDesc Driver::transient_surface(uint32_t w, uint32_t h, Format f) {
    gcs::SurfaceDesc s;
    s.width = w;
    s.height = h;
    s.format = f;
    s.tile = opt.tile;
    s.address = alloc_transient(s.layout().size_bytes());
    return s;
}

// A transient surface as the texture a pixel rectangle's fragments read
// with texelFetch.
static gcs::TextureDesc pixel_texture(const gcs::SurfaceDesc& s) {
    gcs::TextureDesc d;
    d.type = gcs::TextureType::Tex2D;
    d.format = s.format;
    d.complete = true;
    d.levels = 1;
    d.width = s.width;
    d.height = s.height;
    d.tile = s.tile;
    d.address[0][0] = s.address;
    d.min_filter = d.mag_filter = GL_NEAREST;
    d.wrap_s = d.wrap_t = d.wrap_r = GL_CLAMP_TO_EDGE;
    d.max_level = 0;
    return d;
}

gcs::SurfaceDesc Driver::upload_pixels(uint32_t w, uint32_t h, Format f,
                                       std::vector<uint8_t> texels) {
    const gcs::SurfaceDesc s = transient_surface(w, h, f);
    gcs::WriteSurfacePkt p;
    p.dst = s;
    p.w = w;
    p.h = h;
    p.client = Client::Texture;
    p.data = std::move(texels);
    emit(std::move(p));
    return s;
}

// The program that colours a pixel rectangle's fragments: a vertex stage
// that gives every vertex the raster position's colours, texture
// coordinates and distance, and the fixed-function fragment program for
// `kind`. Cached by its key.
Driver::FfProgram* Driver::pixel_program(GlCall& g, Context& c, FfKey::Pixels kind) {
    FfKey key = ff_state_key(c, false, true, GL_TRIANGLES);
    key.pixels = kind;
    const std::string cache_key = "pixels:" + key.text();
    auto it = ff_programs.find(cache_key);
    if (it == ff_programs.end()) {
        std::string vs =
            "#version 130\nuniform vec4 gs_px_color;\nuniform vec4 gs_px_secondary;\n"
            "uniform float gs_px_distance;\n";
        std::string body =
            "  gl_Position = gl_Vertex;\n"
            "  gl_FrontColor = gs_px_color;\n  gl_BackColor = gs_px_color;\n"
            "  gl_FrontSecondaryColor = gs_px_secondary;\n"
            "  gl_BackSecondaryColor = gs_px_secondary;\n"
            "  gl_FogFragCoord = gs_px_distance;\n";
        for (uint32_t u = 0; u < shader::kCompatTextureUnits; ++u) {
            if (!key.tex_target[u]) continue;
            vs += fmt::format("uniform vec4 gs_px_tc{};\n", u);
            body += fmt::format("  gl_TexCoord[{0}] = gs_px_tc{0};\n", u);
        }
        vs += "void main() {\n" + body + "}\n";
        std::vector<shader::ShaderSource> srcs{
            {shader::Stage::Vertex, vs, "pixel rectangle vertex program"},
            {shader::Stage::Fragment, ff_fragment_shader(key, true),
             "pixel rectangle fragment program"}};
        FfProgram ff = link_ff(g, srcs, nullptr);
        if (!ff.linked) return nullptr;
        it = ff_programs.emplace(cache_key, std::move(ff)).first;
    }
    return &it->second;
}

// Draws the fragments of a pixel rectangle: a rectangle covering window
// [x0, x1] x [y0, y1] at the raster position's depth, whose fragment
// program selects each fragment's group of `image` as kFfPixelRect places
// it (origin and zoom) and discards those that have none.
void Driver::pixel_draw(GlCall& g, Context& c, FfKey::Pixels kind, const gcs::SurfaceDesc& image,
                        const glm::vec4& rect, float x0, float y0, float x1, float y1) {
    // GL 2.1 §3.11: with a fragment shader in use it would colour these
    // fragments too.
    if (c.pipeline && !c.program)
        return g.unsupported(
            fmt::format("{} with a program pipeline bound", std::string(g.call.name())));
    if (c.program) {
        const Program* p = program(g, c, c.program);
        if (p && program_stages(p).second)
            return g.unsupported(
                fmt::format("{} with a fragment shader in use (its fragments would run it)",
                            std::string(g.call.name())));
    }
    const auto targets = current_targets(c);
    if (!targets) return g.gl_error("the draw framebuffer is incomplete");
    const gcs::SurfaceDesc& any = targets->color.valid() ? targets->color : targets->depth;
    const float fw = float(any.width), fh = float(any.height);
    if (fw == 0 || fh == 0) return;
    FfProgram* ff = pixel_program(g, c, kind);
    if (!ff) return;
    Linked& l = *ff->linked;
    const CompatState::Raster& r = c.compat.raster;
    auto set = [&](std::string_view name, std::initializer_list<float> v) {
        set_uniform_floats(l, name, v);
    };
    set("gs_px_color", {r.color.r, r.color.g, r.color.b, r.color.a});
    set("gs_px_secondary", {r.secondary.r, r.secondary.g, r.secondary.b, r.secondary.a});
    set("gs_px_distance", {r.distance});
    for (uint32_t u = 0; u < shader::kCompatTextureCoords; ++u) {
        const glm::vec4& t = r.texcoord[u];
        set(fmt::format("gs_px_tc{}", u), {t.x, t.y, t.z, t.w});
    }
    set(kFfAlphaRef, {c.compat.alpha_ref});
    set(kFfPixelRect, {rect.x, rect.y, rect.z, rect.w});
    set(kFfPixelSize, {float(image.width), float(image.height)});

    // The rectangle in clip coordinates under a viewport over the whole
    // framebuffer and the depth range [0, 1], one pixel wider each side (the
    // fragment program decides which fragments the rectangle makes).
    const float z = 2 * std::clamp(r.window.z, 0.0f, 1.0f) - 1;
    auto cx = [&](float x) { return 2 * x / fw - 1; };
    auto cy = [&](float y) { return 2 * y / fh - 1; };
    const float xa = cx(std::floor(std::min(x0, x1)) - 1), xb = cx(std::ceil(std::max(x0, x1)) + 1);
    const float ya = cy(std::floor(std::min(y0, y1)) - 1), yb = cy(std::ceil(std::max(y0, y1)) + 1);
    const std::vector<float> quad{xa, ya, z, 1, xb, ya, z, 1, xa, yb, z, 1, xb, yb, z, 1};

    const FixedState saved_st = c.st;
    const auto saved_arrays = std::make_pair(c.attribs, c.legacy);
    FixedState& st = c.st;
    st.vp_x = st.vp_y = 0;
    st.vp_w = int32_t(fw);
    st.vp_h = int32_t(fh);
    st.depth_near = 0;
    st.depth_far = 1;
    st.clip_zero_to_one = false;
    st.cull = false;
    st.polygon_mode = kFill;
    st.poly_offset = false;
    st.clip_distances = 0;
    st.polygon_stipple = false;  // GL 2.1 §3.5.2 stipples polygons, not pixel rectangles
    for (VertexAttrib& a : c.attribs) a.enabled = false;
    for (VertexAttrib& a : c.legacy) a.enabled = false;
    VertexAttrib& pos = c.legacy[uint32_t(CompatAttrib::Vertex)];
    pos = VertexAttrib{};
    pos.enabled = true;
    pos.size = 4;
    pos.type = GL_FLOAT;
    pos.client = true;
    pos.data = std::make_shared<std::string>(reinterpret_cast<const char*>(quad.data()),
                                             quad.size() * sizeof(float));
    pixel_image = pixel_texture(image);
    const bool ready = prepare_state(g, c, true, &l, 3);
    c.st = saved_st;
    c.attribs = saved_arrays.first;
    c.legacy = saved_arrays.second;
    pixel_image.reset();
    if (!ready) return;
    count_draw(g, GL_TRIANGLE_STRIP, 4, 1);
    gcs::DrawPkt p;
    p.call_no = g.call.no;
    p.mode = GL_TRIANGLE_STRIP;
    p.count = 4;
    emit(std::move(p));
}

// GL 2.1 §4.3.1 and GL 3.0 §4.3.1: stencil indices, and the depths of a
// depth/stencil rectangle, are "sent directly to the per-fragment
// operations ... treated as a fragment for purposes of the pixel ownership
// and scissor tests; all other per-fragment operations are bypassed", and
// written under the stencil mask (and the depth mask; "the setting of
// DepthTest is ignored"). The copy engine writes them from w x h images at
// the raster position, zoomed.
void Driver::pixel_write(GlCall& g, Context& c, const gcs::SurfaceDesc* depth,
                         const gcs::SurfaceDesc* stencil, uint32_t w, uint32_t h) {
    const auto t = current_targets(c);
    if (!t) return g.gl_error("the draw framebuffer is incomplete");
    if (stencil && !(t->stencil.valid() && gcs::format_info(t->stencil.format).stencil))
        return g.gl_error("stencil indices without a stencil buffer");
    if (depth && !(t->depth.valid() && gcs::format_info(t->depth.format).depth))
        return g.gl_error("depth values without a depth buffer");
    if ((stencil && t->stencil.samples > 1) || (depth && t->depth.samples > 1))
        return g.unsupported(fmt::format("{} of stencil indices into a multisample framebuffer",
                                         std::string(g.call.name())));
    const CompatState& s = c.compat;
    if (s.render_mode != kRender) return;
    if (s.zoom_x <= 0 || s.zoom_y <= 0)
        return g.unsupported(fmt::format("{} of stencil indices with a zoom of ({}, {})",
                                         std::string(g.call.name()), s.zoom_x, s.zoom_y));
    // §3.6.4: the fragments whose centres lie in [xr, xr + zx w) x [yr, yr + zy h).
    const glm::vec2 rp = pixel_origin(s);
    const auto x0 = int64_t(rp.x), y0 = int64_t(rp.y);
    const auto x1 = int64_t(std::ceil(rp.x + s.zoom_x * float(w) - 0.5f)),
               y1 = int64_t(std::ceil(rp.y + s.zoom_y * float(h) - 0.5f));
    int64_t cx0 = x0, cy0 = y0, cx1 = x1, cy1 = y1;
    const FixedState& st = c.st;
    if (st.scissor) {
        cx0 = std::max<int64_t>(cx0, st.sc_x);
        cy0 = std::max<int64_t>(cy0, st.sc_y);
        cx1 = std::min<int64_t>(cx1, int64_t(st.sc_x) + st.sc_w);
        cy1 = std::min<int64_t>(cy1, int64_t(st.sc_y) + st.sc_h);
    }
    if (cx1 <= cx0 || cy1 <= cy0) return;
    const auto zw = uint32_t(x1 - x0), zh = uint32_t(y1 - y0);
    // A zoomed image, replicated first at the size it covers.
    auto zoomed = [&](const gcs::SurfaceDesc& img, uint8_t aspect) {
        if (zw == w && zh == h) return img;
        const gcs::SurfaceDesc big = transient_surface(zw, zh, img.format);
        gcs::CopySurfacePkt p;
        p.src = img;
        p.dst = big;
        p.w = zw;
        p.h = zh;
        p.src_w = w;
        p.src_h = h;
        p.client = Client::Other;
        p.aspects = aspect;
        emit(std::move(p));
        return big;
    };
    emit_render_targets(g, c);
    auto write = [&](const gcs::SurfaceDesc& img, const gcs::SurfaceDesc& dst, uint8_t aspect,
                     uint8_t mask) {
        gcs::CopySurfacePkt p;
        p.src = zoomed(img, aspect);
        p.dst = dst;
        p.src_x = int32_t(cx0 - x0);
        p.src_y = int32_t(cy0 - y0);
        p.dst_x = int32_t(cx0);
        p.dst_y = int32_t(cy0);
        p.w = uint32_t(cx1 - cx0);
        p.h = uint32_t(cy1 - cy0);
        p.client = Client::Depth;
        p.aspects = aspect;
        p.stencil_mask = mask;
        emit(std::move(p));
    };
    if (depth && st.depth_mask) write(*depth, t->depth, gcs::kCopyDepth, 0xff);
    const auto smask = uint8_t(st.front.write_mask & 0xff);
    if (stencil && smask) write(*stencil, t->stencil, gcs::kCopyStencil, smask);
}

// ---- glBitmap, glDrawPixels, glCopyPixels -------------------------------------

// glBitmap(width, height, xorig, yorig, xmove, ymove, bitmap) (GL 2.1
// §3.7): with a valid raster position, a fragment for each 1 bit, at
// (floor(xr - xo) + i, floor(yr - yo) + j), with the raster position's z,
// colour and texture coordinates; then the raster position moves by
// (xmove, ymove). The bits unpack as a GL_BITMAP image does (unpack_bitmap).
void Driver::gl_bitmap(GlCall& g) {
    Context* c = g.need_ctx();
    if (!c) return;
    const int64_t w = g.i(0), h = g.i(1);
    if (w < 0 || h < 0) return g.gl_error("negative bitmap size");
    CompatState::Raster& r = c->compat.raster;
    // Mesa leaves the raster position where it was under rasterizer discard.
    if (!r.valid || c->st.rasterizer_discard) return;
    if (w > 0 && h > 0) {
        const Value& bits = g.v(6);
        if (bits.kind() != Value::Kind::Blob)
            return g.unsupported(bits.is_null() ? "glBitmap of a bitmap the trace does not hold"
                                                : "glBitmap from a pixel unpack buffer");
        uint64_t need = 0;
        auto texels = unpack_bitmap(uint32_t(w), uint32_t(h), c->unpack, bits.blob_span(), need);
        if (!texels)
            g.bad(fmt::format("a {}x{} bitmap needs {} bytes but the trace holds {}", w, h, need,
                              bits.blob_span().size()));
        for (uint8_t& t : *texels) t = t ? 255 : 0;
        const gcs::SurfaceDesc img =
            upload_pixels(uint32_t(w), uint32_t(h), Format::R8, std::move(*texels));
        // Mesa (llvmpipe's reference) adds 0.0001 before the floor, so that a
        // raster position computed a rounding error below a whole pixel
        // (20 - 2^-20 from an ortho projection) still starts there.
        constexpr float kEpsilon = 0.0001f;
        const float xll = std::floor(r.window.x + kEpsilon - g.f(2)),
                    yll = std::floor(r.window.y + kEpsilon - g.f(3));
        pixel_draw(g, *c, FfKey::Pixels::Bitmap, img, {xll, yll, 1, 1}, xll, yll, xll + float(w),
                   yll + float(h));
    }
    r.window.x += g.f(4);
    r.window.y += g.f(5);
}

// glDrawPixels(width, height, format, type, data) (GL 2.1 §3.6.4): ignored
// where the raster position is invalid; colours and depths become
// fragments at the raster position (zoomed), the other values from the
// raster position; stencil indices and depth/stencil pairs are written.
void Driver::gl_draw_pixels(GlCall& g) {
    Context* c = g.need_ctx();
    if (!c) return;
    const int64_t w = g.i(0), h = g.i(1);
    const uint32_t format = g.u(2), type = g.u(3);
    if (w < 0 || h < 0) return g.gl_error("negative size");
    if (const std::string e = pixel_format_error(format, type); !e.empty()) return g.gl_error(e);
    if (format == kColorIndex || type == kBitmap)
        return g.unsupported("glDrawPixels of colour indices or a bitmap (pixel maps)");
    const CompatState& s = c->compat;
    if (!s.raster.valid || w == 0 || h == 0 || c->st.rasterizer_discard || s.render_mode != kRender)
        return;
    const Value& pixels = g.v(4);
    if (pixels.kind() != Value::Kind::Blob)
        return g.unsupported(pixels.is_null() ? "glDrawPixels of an image the trace does not hold"
                                              : "glDrawPixels from a pixel unpack buffer");
    const bool indices =
        format == kStencilIndex || format == kDepthComponent || format == kDepthStencil;
    const uint32_t group = client_pixel_bytes(format, type);
    uint64_t need = 0;
    const auto data = select_client_image(group, client_swap_bytes(format, type), uint32_t(w),
                                          uint32_t(h), 1, c->unpack, pixels.blob_span(), need);
    if (!data)
        g.bad(fmt::format("a {}x{} image needs {} bytes but the trace holds {}", w, h, need,
                          pixels.blob_span().size()));
    const auto uw = uint32_t(w), uh = uint32_t(h);
    const size_t n = size_t(uw) * uh;
    const glm::vec4 rect(pixel_origin(s), s.zoom_x, s.zoom_y);
    const float x1 = rect.x + s.zoom_x * float(w), y1 = rect.y + s.zoom_y * float(h);
    if (!indices) {
        // 8-bit data keeps its values exactly in RGBA8; the rest in floats.
        const bool bytes = type == GL_UNSIGNED_BYTE || type == kUInt8888 || type == kUInt8888Rev;
        const auto storage = internal_storage(bytes ? 0x8058 /* GL_RGBA8 */ : 0x8814 /* RGBA32F */);
        const gcs::SurfaceDesc img =
            upload_pixels(uw, uh, storage->format,
                          unpack_image(format, type, *storage, uw, uh, 1, *data, &s.transfer));
        return pixel_draw(g, *c, FfKey::Pixels::Color, img, rect, rect.x, rect.y, x1, y1);
    }
    std::vector<uint8_t> depths, stencils;
    if (format != kStencilIndex) depths.resize(n * 4);
    if (format != kDepthComponent) stencils.resize(n);
    for (size_t i = 0; i < n; ++i) {
        const uint8_t* p = data->data() + i * group;
        if (!depths.empty()) {
            const float d = depth_of(type, p, s.transfer.depth_scale, s.transfer.depth_bias);
            std::memcpy(depths.data() + i * 4, &d, 4);
        }
        if (!stencils.empty()) stencils[i] = stencil_of(type, p);
    }
    if (format == kDepthComponent) {
        if (const auto t = current_targets(*c); !t || !t->depth.valid())
            return g.gl_error("depth values without a depth buffer");
        const gcs::SurfaceDesc img = upload_pixels(uw, uh, Format::D32F, std::move(depths));
        return pixel_draw(g, *c, FfKey::Pixels::Depth, img, rect, rect.x, rect.y, x1, y1);
    }
    const gcs::SurfaceDesc st = upload_pixels(uw, uh, Format::S8, std::move(stencils));
    if (format == kStencilIndex) return pixel_write(g, *c, nullptr, &st, uw, uh);
    const gcs::SurfaceDesc dp = upload_pixels(uw, uh, Format::D32F, std::move(depths));
    pixel_write(g, *c, &dp, &st, uw, uh);
}

// glCopyPixels(x, y, width, height, type) (GL 2.1 §4.3.3): "as if the
// pixels were read by ReadPixels and then written by DrawPixels": the read
// framebuffer's rectangle is copied to a transient image first (so the
// source and destination may overlap), then drawn or written as
// glDrawPixels would.
void Driver::gl_copy_pixels(GlCall& g) {
    Context* c = g.need_ctx();
    if (!c) return;
    const int64_t w = g.i(2), h = g.i(3);
    const uint32_t type = g.u(4);
    if (w < 0 || h < 0) return g.gl_error("negative size");
    if (type != kCopyColor && type != kCopyDepthType && type != kCopyStencilType &&
        type != kDepthStencil)
        return g.gl_error(fmt::format("glCopyPixels of type 0x{:x}", type));
    const auto src = framebuffer_targets(*c, c->read_framebuffer);
    if (!src) return g.gl_error("the read framebuffer is incomplete");
    if (c->read_framebuffer && std::max(src->color.samples, src->depth.samples) > 1)
        return g.gl_error("glCopyPixels from a multisample framebuffer object");
    const CompatState& s = c->compat;
    if (!s.raster.valid || w == 0 || h == 0 || c->st.rasterizer_discard || s.render_mode != kRender)
        return;
    const auto uw = uint32_t(w), uh = uint32_t(h);
    auto copy = [&](const gcs::SurfaceDesc& from, Format f, uint8_t aspect) {
        const gcs::SurfaceDesc img = transient_surface(uw, uh, f);
        gcs::CopySurfacePkt p;
        p.src = from;
        p.dst = img;
        p.src_x = int32_t(g.i(0));
        p.src_y = int32_t(g.i(1));
        p.w = uw;
        p.h = uh;
        p.client = Client::Texture;
        p.aspects = aspect;
        emit(std::move(p));
        return img;
    };
    const glm::vec4 rect(pixel_origin(s), s.zoom_x, s.zoom_y);
    const float x1 = rect.x + s.zoom_x * float(w), y1 = rect.y + s.zoom_y * float(h);
    const bool has_depth = src->depth.valid() && gcs::format_info(src->depth.format).depth;
    const bool has_stencil = src->stencil.valid() && gcs::format_info(src->stencil.format).stencil;
    if ((type == kCopyColor && !s.transfer.color_identity()) ||
        (type != kCopyColor && type != kCopyStencilType && !s.transfer.depth_identity()))
        return g.unsupported("glCopyPixels with pixel transfer scales or biases set");
    emit_render_targets(g, *c);
    if (type == kCopyColor) {
        if (!src->color.valid()) return g.gl_error("no colour buffer to read");
        const gcs::SurfaceDesc img = copy(src->color, Format::RGBA32F, 0);
        return pixel_draw(g, *c, FfKey::Pixels::Color, img, rect, rect.x, rect.y, x1, y1);
    }
    if (type == kCopyDepthType) {
        if (!has_depth) return g.gl_error("no depth buffer to read");
        const gcs::SurfaceDesc img = copy(src->depth, Format::D32F, gcs::kCopyDepth);
        return pixel_draw(g, *c, FfKey::Pixels::Depth, img, rect, rect.x, rect.y, x1, y1);
    }
    if (!has_stencil || (type == kDepthStencil && !has_depth))
        return g.gl_error("no stencil (or depth) buffer to read");
    const gcs::SurfaceDesc st = copy(src->stencil, Format::S8, gcs::kCopyStencil);
    if (type == kCopyStencilType) return pixel_write(g, *c, nullptr, &st, uw, uh);
    const gcs::SurfaceDesc dp = copy(src->depth, Format::D32F, gcs::kCopyDepth);
    pixel_write(g, *c, &dp, &st, uw, uh);
}

// glPixelTransfer{if}(pname, param) (GL 2.1 §3.6.3, Table 3.2): the colour
// and depth scales and biases; pixel maps and colour-index shifts, which
// the driver does not apply, only at their initial values.
void Driver::gl_pixel_transfer(GlCall& g) {
    Context* c = g.need_ctx();
    if (!c) return;
    const uint32_t pname = g.u(0);
    const float v = g.f(1);
    PixelTransfer& t = c->compat.transfer;
    switch (pname) {
        case 0x0D14:  // GL_RED_SCALE
        case 0x0D18:  // GL_GREEN_SCALE
        case 0x0D1A:  // GL_BLUE_SCALE
        case 0x0D1C:  // GL_ALPHA_SCALE
            t.scale[pname == 0x0D14 ? 0 : (pname - 0x0D16) / 2] = v;
            return;
        case 0x0D15:  // GL_RED_BIAS
        case 0x0D19:  // GL_GREEN_BIAS
        case 0x0D1B:  // GL_BLUE_BIAS
        case 0x0D1D:  // GL_ALPHA_BIAS
            t.bias[pname == 0x0D15 ? 0 : (pname - 0x0D17) / 2] = v;
            return;
        case 0x0D1E:  // GL_DEPTH_SCALE
            t.depth_scale = v;
            return;
        case 0x0D1F:  // GL_DEPTH_BIAS
            t.depth_bias = v;
            return;
        case 0x0D10:  // GL_MAP_COLOR
        case 0x0D11:  // GL_MAP_STENCIL
        case 0x0D12:  // GL_INDEX_SHIFT
        case 0x0D13:  // GL_INDEX_OFFSET
            if (v != 0)
                g.unsupported(
                    fmt::format("pixel transfer 0x{:x} = {} (pixel maps and colour "
                                "indices)",
                                pname, v));
            return;
        default:
            g.unsupported(fmt::format("pixel transfer parameter 0x{:x}", pname));
    }
}

// glLineStipple(factor, pattern) (GL 2.1 §3.4.2): "factor is clamped to
// lie between 1 and 256", the pattern's 16 bits.
void Driver::gl_line_stipple(GlCall& g) {
    Context* c = g.need_ctx();
    if (!c) return;
    c->st.stipple_factor = uint32_t(std::clamp<int64_t>(g.i(0), 1, 256));
    c->st.stipple_pattern = g.u(1) & 0xffff;
}

// glRenderMode(mode) (GL 2.1 §5.2, §5.3); its answer, the number of hits or
// values recorded, is the application's.
void Driver::gl_render_mode(GlCall& g) {
    Context* c = g.need_ctx();
    if (!c) return;
    const uint32_t mode = g.u(0);
    if (mode != kRender && mode != kSelect && mode != kFeedback)
        return g.gl_error(fmt::format("render mode 0x{:x}", mode));
    c->compat.render_mode = mode;
}

// glPolygonStipple(mask) (GL 2.1 §3.5.2): a 32 x 32 bitmap, "unpacked ...
// as if DrawPixels with format COLOR_INDEX and type BITMAP".
void Driver::gl_polygon_stipple(GlCall& g) {
    Context* c = g.need_ctx();
    if (!c) return;
    // apitrace records the pattern as its 128 bytes, an array or a blob.
    const Value& mask = g.v(0);
    std::vector<uint8_t> bytes;
    if (mask.kind() == Value::Kind::Blob) {
        const auto b = mask.blob_span();
        bytes.assign(b.begin(), b.end());
    } else if (mask.kind() == Value::Kind::Array) {
        for (int64_t v : g.ints(0)) bytes.push_back(uint8_t(v));
    } else {
        return g.unsupported(mask.is_null()
                                 ? "glPolygonStipple of a pattern the trace does not hold"
                                 : "glPolygonStipple from a pixel unpack buffer");
    }
    uint64_t need = 0;
    const auto bits = unpack_bitmap(32, 32, c->unpack, bytes, need);
    if (!bits)
        g.bad(fmt::format("a 32x32 stipple needs {} bytes but the trace holds {}", need,
                          bytes.size()));
    for (uint32_t y = 0; y < 32; ++y) {
        uint32_t row = 0;
        for (uint32_t x = 0; x < 32; ++x) row |= uint32_t((*bits)[y * 32 + x]) << x;
        c->st.stipple_rows[y] = row;
    }
}

// ---- The accumulation buffer (GL 2.1 §4.2.3, §4.2.4) -------------------------

// glClearAccum(r, g, b, a): "clamped to the range [-1, 1]".
void Driver::gl_clear_accum(GlCall& g) {
    Context* c = g.need_ctx();
    if (!c) return;
    for (size_t i = 0; i < 4; ++i) c->compat.accum_clear[i] = std::clamp(g.f(i), -1.0f, 1.0f);
}

// glAccum(op, value). The copy engine carries each operation out over the
// window's pixels inside the scissor box, in the integer arithmetic of
// Mesa's accum.c, which does it on the CPU over the mapped buffers.
void Driver::gl_accum(GlCall& g) {
    Context* c = g.need_ctx();
    if (!c) return;
    using gcs::AccumOp;
    AccumOp op;
    switch (g.u(0)) {
        case 0x0100:
            op = AccumOp::Accum;
            break;  // GL_ACCUM
        case 0x0101:
            op = AccumOp::Load;
            break;  // GL_LOAD
        case 0x0102:
            op = AccumOp::Return;
            break;  // GL_RETURN
        case 0x0103:
            op = AccumOp::Mult;
            break;  // GL_MULT
        case 0x0104:
            op = AccumOp::Add;
            break;  // GL_ADD
        default:
            return g.gl_error("glAccum of an unknown operation");
    }
    accum_op(g, *c, op, g.f(1));
}

void Driver::accum_op(GlCall& g, Context& c, gcs::AccumOp op, float value) {
    using gcs::AccumOp;
    const bool clear = op == AccumOp::Clear;
    if (!c.desktop || !c.compat_profile)
        return g.gl_error("the accumulation buffer outside a compatibility context");
    // "If there is no accumulation buffer ... the error INVALID_OPERATION"
    // (a framebuffer object has none); glClear then just leaves it out.
    auto it = c.framebuffer == 0 ? surfaces.find(c.draw_surface) : surfaces.end();
    Surface* s = it != surfaces.end() ? &it->second : nullptr;
    if (!s || !s->accum || !s->accum_buffer.valid() || !s->color.valid()) {
        if (clear) return;
        return g.gl_error("glAccum without an accumulation buffer");
    }
    // Mesa: "glAccum(different read/draw buffers)".
    if (!clear && c.read_framebuffer != c.framebuffer)
        return g.gl_error("glAccum with different read and draw framebuffers");
    if (c.compat.render_mode != kRender || c.st.rasterizer_discard) return;
    // Mesa skips the operations that change nothing.
    if ((op == AccumOp::Add || op == AccumOp::Accum) && value == 0.0f) return;
    if (op == AccumOp::Mult && value == 1.0f) return;
    if (s->samples > 1) return g.unsupported("the accumulation buffer of a multisample window");
    int64_t x0 = 0, y0 = 0, x1 = s->w, y1 = s->h;
    const FixedState& st = c.st;
    if (st.scissor) {
        x0 = std::max<int64_t>(x0, st.sc_x);
        y0 = std::max<int64_t>(y0, st.sc_y);
        x1 = std::min<int64_t>(x1, int64_t(st.sc_x) + st.sc_w);
        y1 = std::min<int64_t>(y1, int64_t(st.sc_y) + st.sc_h);
    }
    if (x1 <= x0 || y1 <= y0) return;
    // GL_RETURN writes the draw buffers: none under glDrawBuffer(GL_NONE).
    if (op == AccumOp::Return && (c.default_draw_none || (st.color_mask & 0xf) == 0)) return;
    // Mesa's GLX windows on llvmpipe have sRGB-capable colour buffers
    // (B8G8R8A8_SRGB), which draws write as they are while
    // GL_FRAMEBUFFER_SRGB is off; accum.c reads and writes them through that
    // format, so LOAD and ACCUM decode sRGB and RETURN encodes it. The bytes
    // are laid out as RGBA8's, so the copy engine is given that view of them.
    gcs::SurfaceDesc color = s->color;
    if (color.format == Format::RGBA8) color.format = Format::SRGBA8;
    gcs::CopySurfacePkt p;
    p.src = op == AccumOp::Return ? s->accum_buffer : color;
    p.dst = op == AccumOp::Return ? color : s->accum_buffer;
    p.src_x = p.dst_x = int32_t(x0);
    p.src_y = p.dst_y = int32_t(y0);
    p.w = uint32_t(x1 - x0);
    p.h = uint32_t(y1 - y0);
    p.client = op == AccumOp::Return ? Client::Color : Client::Other;
    p.accum = op;
    p.accum_value = value;
    p.accum_clear = c.compat.accum_clear;
    p.color_mask = uint8_t(st.color_mask & 0xf);
    emit(std::move(p));
}

void Driver::register_pixels() {
    auto& h = handlers;
    for (const char* n : {"2", "3", "4"})
        for (const char* t : {"s", "i", "f", "d"})
            for (const char* v : {"", "v"}) {
                h[std::string("glRasterPos") + n + t + v] = &Driver::gl_raster_pos;
                if (n[0] != '4') h[std::string("glWindowPos") + n + t + v] = &Driver::gl_window_pos;
            }
    h["glPixelZoom"] = &Driver::gl_pixel_zoom;
    h["glBitmap"] = &Driver::gl_bitmap;
    h["glDrawPixels"] = &Driver::gl_draw_pixels;
    h["glCopyPixels"] = &Driver::gl_copy_pixels;
    h["glPolygonStipple"] = &Driver::gl_polygon_stipple;
    h["glRenderMode"] = &Driver::gl_render_mode;
    h["glLineStipple"] = &Driver::gl_line_stipple;
    h["glPixelTransferi"] = &Driver::gl_pixel_transfer;
    h["glPixelTransferf"] = &Driver::gl_pixel_transfer;
    h["glClearAccum"] = &Driver::gl_clear_accum;
    h["glAccum"] = &Driver::gl_accum;
}

}  // namespace gpusim::driver
