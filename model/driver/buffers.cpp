// Buffers and vertex arrays: buffer objects, their data and mappings, vertex array objects and
// vertex attributes.

#include "driver/driver.hpp"

#include <algorithm>
#include <cstring>

#include "common/error.hpp"

namespace gpusim::driver {

void Driver::gl_gen_buffers(GlCall& g) {
    if (auto* c = g.need_ctx()) gen(g, c->share->buffers);
}

void Driver::gl_delete_buffers(GlCall& g) {
    Context* c = g.need_ctx();
    if (!c) return;
    for (int64_t n64 : g.ints(1)) {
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

Buffer* Driver::bound_buffer(GlCall& g, Context& c, uint32_t target) {
    uint32_t n = 0;
    if (target == GL_ARRAY_BUFFER)
        n = c.array_buffer;
    else if (target == GL_ELEMENT_ARRAY_BUFFER)
        n = c.element_buffer;
    else if (target == GL_UNIFORM_BUFFER)
        n = c.uniform_buffer;
    else if (target == GL_TEXTURE_BUFFER)
        n = c.texture_buffer;
    else {
        g.unsupported(fmt::format("buffer target 0x{:x}", target));
        return nullptr;
    }
    if (n == 0) {
        g.gl_error("no buffer bound");
        return nullptr;
    }
    return &c.share->buffers[n];
}

Client Driver::client_for(uint32_t target) {
    return target == GL_ELEMENT_ARRAY_BUFFER ? Client::Index
           : target == GL_UNIFORM_BUFFER     ? Client::Uniform
           : target == GL_TEXTURE_BUFFER     ? Client::Texture
                                             : Client::Vertex;
}

void Driver::gl_bind_buffer(GlCall& g) {
    Context* c = g.need_ctx();
    if (!c) return;
    uint32_t target = g.u(0), n = g.u(1);
    if (n) c->share->buffers.try_emplace(n);
    if (target == GL_ARRAY_BUFFER)
        c->array_buffer = n;
    else if (target == GL_ELEMENT_ARRAY_BUFFER)
        c->element_buffer = n;
    else if (target == GL_UNIFORM_BUFFER)
        c->uniform_buffer = n;
    else if (target == GL_TEXTURE_BUFFER)
        c->texture_buffer = n;
    else
        g.unsupported(fmt::format("buffer target 0x{:x}", target));
}

// glBindBufferBase(target, index, buffer) and glBindBufferRange(target,
// index, buffer, offset, size): an indexed uniform buffer binding, and
// the generic binding too.
void Driver::gl_bind_buffer_range(GlCall& g) {
    Context* c = g.need_ctx();
    if (!c) return;
    const uint32_t target = g.u(0), index = g.u(1), n = g.u(2);
    if (target != GL_UNIFORM_BUFFER)
        return g.unsupported(fmt::format("indexed buffer target 0x{:x}", target));
    if (index >= kMaxUniformBufferBindings)
        return g.gl_error("uniform buffer binding out of range");
    if (n) c->share->buffers.try_emplace(n);
    UniformBinding b;
    b.buffer = n;
    if (g.entry == "glBindBufferRange") {
        if (g.i(3) < 0 || g.i(4) <= 0) return g.gl_error("bad range");
        b.offset = uint64_t(g.i(3));
        b.size = uint64_t(g.i(4));
    }
    c->uniform_bindings[index] = b;
    c->uniform_buffer = n;
}

void Driver::gl_gen_vertex_arrays(GlCall& g) {
    if (auto* c = g.need_ctx())
        for (int64_t n : g.ints(1))
            if (n > 0) c->vertex_arrays.try_emplace(static_cast<uint32_t>(n));
}

void Driver::gl_bind_vertex_array(GlCall& g) {
    Context* c = g.need_ctx();
    if (!c) return;
    const uint32_t n = g.u(0);
    if (n && !c->vertex_arrays.count(n)) return g.gl_error("unknown vertex array");
    if (n == c->vertex_array) return;
    VertexArrayState& old = c->vertex_arrays[c->vertex_array];
    old.attribs = c->attribs;
    old.legacy = c->legacy;
    old.edge_flags = c->edge_flags;
    old.element_buffer = c->element_buffer;
    const VertexArrayState& now = c->vertex_arrays[n];
    c->attribs = now.attribs;
    c->legacy = now.legacy;
    c->edge_flags = now.edge_flags;
    c->element_buffer = now.element_buffer;
    c->vertex_array = n;
}

void Driver::gl_delete_vertex_arrays(GlCall& g) {
    Context* c = g.need_ctx();
    if (!c) return;
    for (int64_t n64 : g.ints(1)) {
        const auto n = static_cast<uint32_t>(n64);
        if (n == 0 || !c->vertex_arrays.count(n)) continue;
        if (c->vertex_array == n) {
            // Deleting the bound object binds the default one (§10.3.1).
            c->vertex_arrays[n].attribs = c->attribs;
            const VertexArrayState& def = c->vertex_arrays[0];
            c->attribs = def.attribs;
            c->legacy = def.legacy;
            c->edge_flags = def.edge_flags;
            c->element_buffer = def.element_buffer;
            c->vertex_array = 0;
        }
        c->vertex_arrays.erase(n);
    }
}

void Driver::gl_vertex_attrib_divisor(GlCall& g) {
    Context* c = g.need_ctx();
    if (!c) return;
    if (VertexAttrib* a = attrib(g, *c, 0)) a->divisor = g.u(1);
}

void Driver::write_buffer(GlCall& g, Buffer& b, uint64_t offset, const uint8_t* data, uint64_t size,
                          Client client) {
    if (offset + size > b.size)
        g.bad(fmt::format("write of {} bytes at offset {} past the end of a {}-byte buffer", size,
                          offset, b.size));
    if (size == 0) return;
    std::memcpy(b.mirror.data() + offset, data, size);
    emit(gcs::WriteMemPkt{b.address + offset, client, std::vector<uint8_t>(data, data + size)});
}

// glBufferData(target, size, data, usage), and glBufferStorage(target,
// size, data, flags) (GL 4.6 §6.2), which makes the store immutable: later
// glBufferData or glBufferStorage on it are INVALID_OPERATION. The usage
// and flags are hints and mapping permissions, which replay needs not check
// (the trace was valid on the driver it was captured on); a persistent
// mapping's writes reach the trace as memcpy calls, like any mapping's.
void Driver::gl_buffer_data(GlCall& g) {
    Context* c = g.need_ctx();
    if (!c) return;
    uint32_t target = g.u(0);
    Buffer* b = bound_buffer(g, *c, target);
    if (!b) return;
    int64_t size = g.i(1);
    if (size < 0) return g.gl_error("negative size");
    if (b->immutable) return g.gl_error("the buffer's storage is immutable");
    if (g.entry == "glBufferStorage") {
        if (size == 0) return g.gl_error("zero size");
        b->immutable = true;
    }
    if (b->address) heap.free(b->address);
    b->size = static_cast<uint64_t>(size);
    b->address = alloc(std::max<uint64_t>(b->size, 1));
    b->mirror.assign(b->size, 0);
    const Value& data = g.v(2);
    if (data.kind() == Value::Kind::Blob) {
        if (data.bytes().size() < b->size) g.bad("buffer data blob is smaller than the size");
        write_buffer(g, *b, 0, data.blob_span().data(), b->size, client_for(target));
    }
}

void Driver::gl_buffer_sub_data(GlCall& g) {
    Context* c = g.need_ctx();
    if (!c) return;
    uint32_t target = g.u(0);
    Buffer* b = bound_buffer(g, *c, target);
    if (!b) return;
    int64_t off = g.i(1), size = g.i(2);
    const Value& data = g.v(3);
    if (off < 0 || size < 0 || uint64_t(off + size) > b->size)
        return g.gl_error("range out of bounds");
    if (data.kind() != Value::Kind::Blob) return;
    if (data.bytes().size() < uint64_t(size)) g.bad("data blob is smaller than the size");
    write_buffer(g, *b, static_cast<uint64_t>(off), data.blob_span().data(),
                 static_cast<uint64_t>(size), client_for(target));
}

void Driver::gl_map_buffer(GlCall& g) {
    const Call& c = g.call;
    Context* ctxp = g.need_ctx();
    if (!ctxp) return;
    uint32_t target = g.u(0);
    Buffer* b = bound_buffer(g, *ctxp, target);
    if (!b) return;
    b->map_pointer = c.has_ret ? c.ret.to_uint() : 0;
    if (g.entry == "glMapBufferRange" || g.entry == "glMapBufferRangeEXT") {
        b->map_offset = static_cast<uint64_t>(g.i(1));
        b->map_length = static_cast<uint64_t>(g.i(2));
    } else {
        b->map_offset = 0;
        b->map_length = b->size;
    }
}

void Driver::gl_unmap_buffer(GlCall& g) {
    Context* c = g.need_ctx();
    if (!c) return;
    Buffer* b = bound_buffer(g, *c, g.u(0));
    if (!b) return;
    b->map_pointer = 0;
    b->map_length = 0;
}

// apitrace records the application's writes into a mapped range as
// memcpy(dest, src blob, n) calls.
void Driver::memcpy_call(GlCall& g) {
    uint64_t dest = g.v(0).to_uint();
    const Value& src = g.v(1);
    uint64_t n = g.v(2).to_uint();
    if (src.kind() != Value::Kind::Blob || src.bytes().size() < n) g.bad("memcpy without its data");
    for (auto& [h, ctx] : contexts) {
        for (auto& [name, b] : ctx.share->buffers) {
            if (!b.map_pointer || dest < b.map_pointer || dest + n > b.map_pointer + b.map_length)
                continue;
            uint64_t off = b.map_offset + (dest - b.map_pointer);
            Client cl = ctx.element_buffer == name ? Client::Index : Client::Vertex;
            write_buffer(g, b, off, src.blob_span().data(), n, cl);
            return;
        }
    }
    g.unsupported("memcpy into memory that is not a mapped buffer range");
}

VertexAttrib* Driver::attrib(GlCall& g, Context& c, size_t arg) {
    uint32_t idx = g.u(arg);
    if (idx >= gcs::kMaxAttribs) {
        g.gl_error("attribute index out of range");
        return nullptr;
    }
    return &c.attribs[idx];
}

void Driver::gl_enable_attrib(GlCall& g) {
    Context* c = g.need_ctx();
    if (!c) return;
    if (VertexAttrib* a = attrib(g, *c, 0)) a->enabled = g.entry == "glEnableVertexAttribArray";
}

void Driver::gl_vertex_attrib_pointer(GlCall& g) {
    Context* c = g.need_ctx();
    if (!c) return;
    VertexAttrib* a = attrib(g, *c, 0);
    if (!a) return;
    const bool integer = g.entry == "glVertexAttribIPointer";
    set_vertex_array(g, *c, *a, g.u(1), g.u(2), integer ? false : g.i(3) != 0, integer,
                     g.u(integer ? 3 : 4), integer ? 4 : 5);
}

void Driver::set_vertex_array(GlCall& g, Context& c, VertexAttrib& a, uint32_t size, uint32_t type,
                              bool normalized, bool integer, uint32_t stride, size_t pointer_arg) {
    a.size = size;
    a.type = type;
    a.integer = integer;
    a.normalized = normalized;
    a.stride = stride;
    const Value& ptr = g.v(pointer_arg);
    if (a.size < 1 || a.size > 4) return g.gl_error("bad size");
    if (!gcs::gl_type_bytes(a.type) || a.type == GL_FIXED)
        return g.unsupported(fmt::format("vertex attribute type 0x{:x}", a.type));
    // GL_DOUBLE is desktop GL's, and not an integer attribute's type.
    if (a.type == 0x140A && (!c.desktop || integer))
        return g.gl_error("a vertex attribute of type GL_DOUBLE");
    // GL 4.6 §10.3.1: the packed types take four components (BGRA order is
    // not supported here), and are not integer attributes.
    if (gcs::gl_type_packed(a.type) && (integer || a.size != 4))
        return g.unsupported(fmt::format("vertex attribute of packed type 0x{:x} with size {}{}",
                                         a.type, a.size, integer ? " (an integer attribute)" : ""));
    if (ptr.kind() == Value::Kind::Blob) {
        a.client = true;
        a.data = std::make_shared<std::string>(ptr.bytes());
        a.buffer = 0;
        a.offset = 0;
    } else {
        a.client = false;
        a.data.reset();
        a.buffer = c.array_buffer;
        // With no buffer bound this is a pointer into user memory, which
        // apitrace captures (as a fake call with the bytes) only before a
        // draw that reads it: a draw without the bytes is the error.
        a.offset = ptr.to_uint();
    }
}

void Driver::gl_vertex_attrib(GlCall& g) {
    Context* c = g.need_ctx();
    if (!c) return;
    VertexAttrib* a = attrib(g, *c, 0);
    if (!a) return;
    const std::string n(g.entry);  // glVertexAttrib<N>f[v]
    uint32_t comps = uint32_t(n[std::string("glVertexAttrib").size()] - '0');
    std::vector<float> vals;
    if (n.back() == 'v') {
        vals = g.floats(1);
    } else {
        for (uint32_t k = 0; k < comps; ++k) vals.push_back(g.f(1 + k));
    }
    std::array<float, 4> x{0, 0, 0, 1};
    for (uint32_t k = 0; k < comps && k < vals.size(); ++k) x[k] = vals[k];
    // GL 2.1 §2.7: in a compatibility context generic attribute 0 between
    // glBegin and glEnd is the vertex.
    if (g.u(0) == 0 && c->compat.immediate.active) return immediate_vertex(*c, x);
    for (int k = 0; k < 4; ++k) a->current[size_t(k)] = gcs::f32_bits(x[size_t(k)]);
}

void Driver::register_buffers() {
    auto& h = handlers;
    h["glGenBuffers"] = &Driver::gl_gen_buffers;
    h["glDeleteBuffers"] = &Driver::gl_delete_buffers;
    h["glBindBuffer"] = &Driver::gl_bind_buffer;
    h["glBufferData"] = &Driver::gl_buffer_data;
    h["glBufferStorage"] = &Driver::gl_buffer_data;
    h["glBufferSubData"] = &Driver::gl_buffer_sub_data;
    h["glMapBuffer"] = &Driver::gl_map_buffer;
    h["glMapBufferOES"] = &Driver::gl_map_buffer;
    h["glMapBufferRange"] = &Driver::gl_map_buffer;
    h["glMapBufferRangeEXT"] = &Driver::gl_map_buffer;
    h["glUnmapBufferOES"] = &Driver::gl_unmap_buffer;
    h["glUnmapBuffer"] = &Driver::gl_unmap_buffer;
    h["memcpy"] = &Driver::memcpy_call;
    h["glEnableVertexAttribArray"] = &Driver::gl_enable_attrib;
    h["glDisableVertexAttribArray"] = &Driver::gl_enable_attrib;
    h["glVertexAttribPointer"] = &Driver::gl_vertex_attrib_pointer;
    h["glVertexAttribIPointer"] = &Driver::gl_vertex_attrib_pointer;
    for (const char* n :
         {"glVertexAttrib1f", "glVertexAttrib2f", "glVertexAttrib3f", "glVertexAttrib4f",
          "glVertexAttrib1fv", "glVertexAttrib2fv", "glVertexAttrib3fv", "glVertexAttrib4fv"})
        h[n] = &Driver::gl_vertex_attrib;
    h["glVertexAttribDivisor"] = &Driver::gl_vertex_attrib_divisor;
    h["glGenVertexArrays"] = &Driver::gl_gen_vertex_arrays;
    h["glBindVertexArray"] = &Driver::gl_bind_vertex_array;
    h["glDeleteVertexArrays"] = &Driver::gl_delete_vertex_arrays;
    h["glBindBufferBase"] = &Driver::gl_bind_buffer_range;
    h["glBindBufferRange"] = &Driver::gl_bind_buffer_range;
}

}  // namespace gpusim::driver
