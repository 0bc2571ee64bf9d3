// Immediate mode and display lists (GL 2.1 §2.6 and §5.4), lowered into
// what the GPU already draws: the vertices between glBegin and glEnd become
// vertex arrays in transient memory and one draw; a display list keeps the
// commands compiled into it and replays them through the same handlers.

#include <fmt/format.h>

#include <algorithm>
#include <cstring>

#include "driver/driver.hpp"

namespace gpusim::driver {

using shader::CompatAttrib;

namespace {

constexpr uint32_t kCompile = 0x1300, kCompileAndExecute = 0x1301;
constexpr uint32_t kMaxListNesting = 64;  // GL_MAX_LIST_NESTING (Mesa's)

// Commands that are executed at once, never compiled into a display list
// (GL 2.1 §5.4's list, the client and object-creation state after it, and
// window-system calls).
bool compiled(std::string_view e) {
    static const char* prefixes[] = {"glGen",
                                     "glDelete",
                                     "glIs",
                                     "glGet",
                                     "glX",
                                     "egl",
                                     "glMap",
                                     "glUnmap",
                                     "glBuffer",
                                     "glCreate",
                                     "glCheck",
                                     "glReadPixels",
                                     "glReadnPixels",
                                     "glPixelStore",
                                     "glFramebuffer",
                                     "glRenderbuffer",
                                     "glBindFramebuffer",
                                     "glBindRenderbuffer",
                                     "glBindVertexArray",
                                     "glBindBuffer"};
    for (const char* p : prefixes)
        if (e.substr(0, std::strlen(p)) == p) return false;
    static const char* exact[] = {"memcpy",
                                  "glNewList",
                                  "glEndList",
                                  "glFeedbackBuffer",
                                  "glSelectBuffer",
                                  "glRenderMode",
                                  "glEnableClientState",
                                  "glDisableClientState",
                                  "glEnableVertexAttribArray",
                                  "glDisableVertexAttribArray",
                                  "glClientActiveTexture",
                                  "glInterleavedArrays",
                                  "glFlush",
                                  "glFinish",
                                  "glShaderSource",
                                  "glCompileShader",
                                  "glLinkProgram",
                                  "glAttachShader",
                                  "glDetachShader",
                                  "glValidateProgram",
                                  "glBindAttribLocation",
                                  "glBindFragDataLocation",
                                  "glBlitFramebuffer",
                                  "glDrawBuffers",
                                  "glPushClientAttrib",
                                  "glPopClientAttrib"};
    for (const char* x : exact)
        if (e == x) return false;
    if (e.size() > 7 && e.substr(e.size() - 7) == "Pointer") return false;
    return true;
}

bool is_draw(std::string_view e) {
    return e.substr(0, 6) == "glDraw" || e == "glArrayElement" ||
           e.substr(0, 11) == "glMultiDraw" || e.substr(0, 15) == "glMultiModeDraw";
}

}  // namespace

std::vector<float> values(GlCall& g, size_t first, uint32_t n, bool vec) {
    std::vector<float> out;
    if (vec)
        out = g.floats(first);
    else
        for (uint32_t i = 0; i < n; ++i) out.push_back(g.f(first + i));
    if (out.size() < n) g.bad(fmt::format("{} values where {} are needed", out.size(), n));
    return out;
}

bool Driver::compile_into_list(const Call& call, std::string_view entry) {
    Context* c = nullptr;
    if (auto t = current.find(call.thread); t != current.end()) {
        auto it = contexts.find(t->second);
        if (it != contexts.end()) c = &it->second;
    }
    if (!c || !c->compat.compiling || !compiled(entry)) return false;
    ListCommand cmd{call, nullptr, nullptr};
    if (entry == "glBitmap" || entry == "glDrawPixels" || entry == "glPolygonStipple" ||
        entry.substr(0, 10) == "glTexImage" || entry.substr(0, 13) == "glTexSubImage")
        cmd.unpack = std::make_shared<const PixelUnpack>(c->unpack);
    if (is_draw(entry))
        cmd.arrays = std::make_shared<const std::pair<std::array<VertexAttrib, gcs::kMaxAttribs>,
                                                      std::array<VertexAttrib, kCompatAttribs>>>(
            c->attribs, c->legacy);
    c->share->lists[c->compat.compiling].push_back(std::move(cmd));
    return !c->compat.compile_and_execute;
}

void Driver::gl_new_list(GlCall& g) {
    Context* c = g.need_ctx();
    if (!c) return;
    if (c->compat.compiling) return g.gl_error("glNewList while a list is being compiled");
    if (g.u(0) == 0) return g.gl_error("list 0");
    if (g.u(1) != kCompile && g.u(1) != kCompileAndExecute)
        return g.gl_error(fmt::format("list mode 0x{:x}", g.u(1)));
    c->compat.compiling = g.u(0);
    c->compat.compile_and_execute = g.u(1) == kCompileAndExecute;
    c->share->lists[g.u(0)].clear();
}

void Driver::gl_end_list(GlCall& g) {
    Context* c = g.need_ctx();
    if (!c) return;
    if (!c->compat.compiling) return g.gl_error("glEndList without glNewList");
    c->compat.compiling = 0;
}

void Driver::gl_gen_lists(GlCall& g) {
    Context* c = g.need_ctx();
    if (!c || !g.call.has_ret) return;
    const uint32_t base = uint32_t(g.call.ret.to_uint());
    for (uint32_t i = 0; base && i < g.u(0); ++i) c->share->lists[base + i];
}

void Driver::gl_delete_lists(GlCall& g) {
    Context* c = g.need_ctx();
    if (!c) return;
    for (uint32_t i = 0; i < g.u(1); ++i) c->share->lists.erase(g.u(0) + i);
}

void Driver::gl_list_base(GlCall& g) {
    if (Context* c = g.need_ctx()) c->compat.list_base = g.u(0);
}

// Executes list `n` as if its commands were issued now (GL 2.1 §5.4), as
// call number `at`; lists that do not exist do nothing.
void Driver::call_list(GlCall& g, Context& c, uint32_t n) {
    auto it = c.share->lists.find(n);
    if (it == c.share->lists.end()) return;
    if (c.compat.list_depth >= kMaxListNesting) return;  // GL ignores deeper calls
    ++c.compat.list_depth;
    // A copy: the list may be redefined or deleted by what it calls.
    const std::vector<ListCommand> cmds = it->second;
    for (const ListCommand& cmd : cmds) {
        Call call = cmd.call;
        call.no = g.call.no;
        call.thread = g.call.thread;
        // The unpack state of its compilation, for the command only.
        std::optional<PixelUnpack> unpack;
        if (cmd.unpack) {
            unpack = c.unpack;
            c.unpack = *cmd.unpack;
        }
        if (cmd.arrays) {
            auto saved = std::make_pair(c.attribs, c.legacy);
            c.attribs = cmd.arrays->first;
            c.legacy = cmd.arrays->second;
            dispatch(call);
            c.attribs = saved.first;
            c.legacy = saved.second;
        } else {
            dispatch(call);
        }
        if (unpack) c.unpack = *unpack;
    }
    --c.compat.list_depth;
}

void Driver::gl_call_list(GlCall& g) {
    Context* c = g.need_ctx();
    if (!c) return;
    if (g.entry == "glCallList") return call_list(g, *c, g.u(0));
    // glCallLists(n, type, lists): each offset by glListBase.
    const uint32_t n = g.u(0), type = g.u(1);
    const Value& v = g.v(2);
    std::vector<uint32_t> names;
    if (v.kind() == Value::Kind::Blob) {
        const auto bytes = v.blob_span();
        const size_t size = type == GL_UNSIGNED_BYTE || type == GL_BYTE                     ? 1
                            : type == GL_UNSIGNED_SHORT || type == GL_SHORT                 ? 2
                            : type == GL_UNSIGNED_INT || type == GL_INT || type == GL_FLOAT ? 4
                                                                                            : 0;
        if (!size) return g.unsupported(fmt::format("glCallLists of type 0x{:x}", type));
        if (bytes.size() < size_t(n) * size) g.bad("glCallLists: the names are shorter than n");
        for (uint32_t i = 0; i < n; ++i) {
            const uint8_t* p = bytes.data() + i * size;
            uint32_t x = 0;
            if (type == GL_FLOAT) {
                float f;
                std::memcpy(&f, p, 4);
                x = uint32_t(f);
            } else if (size == 1) {
                x = type == GL_BYTE ? uint32_t(int32_t(int8_t(*p))) : *p;
            } else if (size == 2) {
                uint16_t s;
                std::memcpy(&s, p, 2);
                x = type == GL_SHORT ? uint32_t(int32_t(int16_t(s))) : s;
            } else {
                std::memcpy(&x, p, 4);
            }
            names.push_back(x);
        }
    } else {
        for (int64_t x : g.ints(2)) names.push_back(uint32_t(x));
    }
    for (uint32_t x : names) call_list(g, *c, c->compat.list_base + x);
}

// glBegin / glEnd (GL 2.1 §2.6.1): the vertices between them, each with
// the current colour, normal, texture coordinates, ..., are drawn as the
// arrays of one glDrawArrays.
void Driver::gl_begin(GlCall& g) {
    Context* c = g.need_ctx();
    if (!c) return;
    CompatState::Immediate& im = c->compat.immediate;
    if (im.active) return g.gl_error("glBegin inside glBegin/glEnd");
    if (g.u(0) > kPolygon) return g.gl_error(fmt::format("glBegin of mode 0x{:x}", g.u(0)));
    im.active = true;
    im.mode = g.u(0);
    im.count = 0;
    for (auto& d : im.data) d.clear();
    im.edge_flags.clear();
}

void Driver::immediate_vertex(Context& c, const std::array<float, 4>& position) {
    CompatState::Immediate& im = c.compat.immediate;
    for (uint32_t k = 0; k < kCompatAttribs; ++k) {
        const std::array<float, 4>& v =
            k == uint32_t(CompatAttrib::Vertex) ? position : c.compat.current[k];
        im.data[k].insert(im.data[k].end(), v.begin(), v.end());
    }
    im.edge_flags.push_back(c.compat.edge_flag ? 1 : 0);
    ++im.count;
}

// glVertex{234}{sifd}[v]: outside glBegin/glEnd its effect is undefined
// (GL 2.1 §2.6.3), and nothing is drawn.
void Driver::gl_vertex(GlCall& g) {
    Context* c = g.need_ctx();
    if (!c) return;
    const std::string_view e = g.entry;  // glVertex3f
    const uint32_t n = uint32_t(e[8] - '0');
    const std::vector<float> v = values(g, 0, n, e.back() == 'v');
    std::array<float, 4> p{0, 0, 0, 1};
    for (uint32_t i = 0; i < n && i < 4; ++i) p[i] = v[i];
    if (!c->compat.immediate.active) return g.gl_error("glVertex outside glBegin/glEnd");
    immediate_vertex(*c, p);
}

void Driver::gl_end(GlCall& g) {
    Context* c = g.need_ctx();
    if (!c) return;
    CompatState::Immediate& im = c->compat.immediate;
    if (!im.active) return g.gl_error("glEnd without glBegin");
    im.active = false;
    if (im.count == 0) return;
    // The vertices as arrays in user memory, replacing the application's
    // arrays for this draw only (they are not used between glBegin/glEnd).
    auto saved = std::make_pair(c->attribs, c->legacy);
    const VertexAttrib saved_edges = c->edge_flags;
    // Each vertex's edge flag, as an edge flag array.
    c->edge_flags = VertexAttrib{};
    c->edge_flags.enabled = true;
    c->edge_flags.client = true;
    c->edge_flags.data = std::make_shared<std::string>(im.edge_flags.begin(), im.edge_flags.end());
    for (VertexAttrib& a : c->attribs) a.enabled = false;
    for (uint32_t k = 0; k < kCompatAttribs; ++k) {
        VertexAttrib& a = c->legacy[k];
        a = VertexAttrib{};
        a.enabled = true;
        a.size = 4;
        a.type = GL_FLOAT;
        a.client = true;
        a.data = std::make_shared<std::string>(reinterpret_cast<const char*>(im.data[k].data()),
                                               im.data[k].size() * sizeof(float));
    }
    draw_arrays(g, *c, im.mode, 0, im.count, 1);
    c->attribs = saved.first;
    c->legacy = saved.second;
    c->edge_flags = saved_edges;
}

// glRect{sifd}[v] (GL 2.1 §2.10): a polygon of four vertices at z = 0.
void Driver::gl_rect(GlCall& g) {
    Context* c = g.need_ctx();
    if (!c) return;
    const bool vec = g.entry.back() == 'v';
    std::vector<float> a, b;
    if (vec) {
        a = values(g, 0, 2, true);
        b = values(g, 1, 2, true);
    } else {
        a = values(g, 0, 2, false);
        b = values(g, 2, 2, false);
    }
    CompatState::Immediate& im = c->compat.immediate;
    if (im.active) return g.gl_error("glRect inside glBegin/glEnd");
    im.active = true;
    im.mode = kPolygon;
    im.count = 0;
    for (auto& d : im.data) d.clear();
    im.edge_flags.clear();
    immediate_vertex(*c, {a[0], a[1], 0, 1});
    immediate_vertex(*c, {b[0], a[1], 0, 1});
    immediate_vertex(*c, {b[0], b[1], 0, 1});
    immediate_vertex(*c, {a[0], b[1], 0, 1});
    gl_end(g);
}

void Driver::register_immediate() {
    auto& h = handlers;
    h["glBegin"] = &Driver::gl_begin;
    h["glEnd"] = &Driver::gl_end;
    for (const char* n : {"2", "3", "4"})
        for (const char* t : {"s", "i", "f", "d"})
            for (const char* v : {"", "v"})
                h[std::string("glVertex") + n + t + v] = &Driver::gl_vertex;
    for (const char* t : {"s", "i", "f", "d"})
        for (const char* v : {"", "v"}) h[std::string("glRect") + t + v] = &Driver::gl_rect;
    h["glNewList"] = &Driver::gl_new_list;
    h["glEndList"] = &Driver::gl_end_list;
    h["glGenLists"] = &Driver::gl_gen_lists;
    h["glDeleteLists"] = &Driver::gl_delete_lists;
    h["glListBase"] = &Driver::gl_list_base;
    h["glCallList"] = &Driver::gl_call_list;
    h["glCallLists"] = &Driver::gl_call_list;
}

}  // namespace gpusim::driver
