// A draw's geometry shader stage (GL 4.6 §11.3): input primitives assembled
// with their adjacency, warps of invocations over patch memory, and the
// strips they emit turned into primitives, in the order of their input
// primitives and invocations.

#include "func/pipeline.hpp"

#include <GLES3/gl32.h>

#include <algorithm>
#include <bit>

#include "common/error.hpp"

namespace gpusim::func {

using namespace gcs;

namespace {

// The geometry shader input a draw mode makes (GL 4.6 Table 11.3).
isa::GeomInput input_of_mode(uint32_t mode) {
    switch (mode) {
        case GL_POINTS:
            return isa::GeomInput::Points;
        case GL_LINES:
        case GL_LINE_STRIP:
        case GL_LINE_LOOP:
            return isa::GeomInput::Lines;
        case GL_LINES_ADJACENCY:
        case GL_LINE_STRIP_ADJACENCY:
            return isa::GeomInput::LinesAdjacency;
        case GL_TRIANGLES:
        case GL_TRIANGLE_STRIP:
        case GL_TRIANGLE_FAN:
            return isa::GeomInput::Triangles;
        case GL_TRIANGLES_ADJACENCY:
        case GL_TRIANGLE_STRIP_ADJACENCY:
            return isa::GeomInput::TrianglesAdjacency;
        default:
            return isa::GeomInput::None;
    }
}

const char* input_name(isa::GeomInput g) {
    switch (g) {
        case isa::GeomInput::Points:
            return "points";
        case isa::GeomInput::Lines:
            return "lines";
        case isa::GeomInput::LinesAdjacency:
            return "lines_adjacency";
        case isa::GeomInput::Triangles:
            return "triangles";
        case isa::GeomInput::TrianglesAdjacency:
            return "triangles_adjacency";
        default:
            return "none";
    }
}

}  // namespace

void check_geometry_input(const isa::Program& gs, uint32_t mode, bool tessellated,
                          const isa::Program* tes, uint64_t call_no) {
    isa::GeomInput made = input_of_mode(mode);
    if (tessellated && tes) {
        // GL 4.6 §11.3.1: the tessellation primitive generator's output.
        made = tes->tess_point_mode                            ? isa::GeomInput::Points
               : tes->tess_domain == isa::TessDomain::Isolines ? isa::GeomInput::Lines
                                                               : isa::GeomInput::Triangles;
    }
    if (made != gs.geom_input)
        fail(
            "draw at call {}: the geometry shader takes {} but the draw makes {} (GL 4.6 §11.3.1: "
            "an INVALID_OPERATION error, nothing is drawn)",
            call_no, input_name(gs.geom_input), input_name(made));
}

// Input primitives of a geometry shader, each vertex in the order the shader
// sees it (GL 4.6 §10.1 and Table 10.1 for strips with adjacency; the
// numbers there are 1-based, here 0-based).
void assemble_geometry_input(uint32_t mode, const uint32_t* r, uint32_t n, uint32_t& primitive_id,
                             uint32_t instance, std::vector<GeomPrim>& out) {
    auto add = [&](std::initializer_list<uint32_t> v) {
        GeomPrim p{};
        uint32_t k = 0;
        for (uint32_t x : v) p.v[k++] = x;
        p.primitive_id = primitive_id++;
        p.instance = instance;
        out.push_back(p);
    };
    switch (mode) {
        case GL_LINES_ADJACENCY:
            for (uint32_t i = 0; i + 3 < n; i += 4) add({r[i], r[i + 1], r[i + 2], r[i + 3]});
            return;
        case GL_LINE_STRIP_ADJACENCY:
            for (uint32_t i = 0; i + 3 < n; ++i) add({r[i], r[i + 1], r[i + 2], r[i + 3]});
            return;
        case GL_TRIANGLES_ADJACENCY:
            for (uint32_t i = 0; i + 5 < n; i += 6)
                add({r[i], r[i + 1], r[i + 2], r[i + 3], r[i + 4], r[i + 5]});
            return;
        case GL_TRIANGLE_STRIP_ADJACENCY: {
            // Table 10.1: triangle i has the vertices (1-based) 2i+1, 2i+3,
            // 2i+5, the first two swapped when i is odd; its adjacent ones
            // are 2i-1 (3 for the first), then 2i+6 for the last or 2i+7,
            // and 2i+4; with one triangle only: 1 3 5 and 2 6 4.
            if (n < 6) return;
            const uint32_t tris = (n - 4) / 2;
            for (uint32_t i = 0; i < tris; ++i) {
                const bool first = i == 0, last = i + 1 == tris;
                const uint32_t a = 2 * i, b = 2 * i + 2, c = 2 * i + 4;  // 0-based 2i+1, 2i+3, 2i+5
                const uint32_t adj_ab = first ? 1 : 2 * i - 2;
                const uint32_t adj_bc = last ? 2 * i + 5 : 2 * i + 6;
                const uint32_t adj_ca = 2 * i + 3;
                if (i % 2 == 0)
                    add({r[a], r[adj_ab], r[b], r[adj_bc], r[c], r[adj_ca]});
                else
                    add({r[b], r[adj_ab], r[a], r[adj_ca], r[c], r[adj_bc]});
            }
            return;
        }
        default: {
            std::vector<Primitive> prims;
            assemble(mode, r, n, prims);
            for (const Primitive& p : prims) {
                if (p.count == 1)
                    add({p.v[0]});
                else if (p.count == 2)
                    add({p.v[0], p.v[1]});
                else
                    add({p.v[0], p.v[1], p.v[2]});
            }
            return;
        }
    }
}

void DrawRun::setup_geometry() {
    const uint32_t W = g_.cfg_.warp_width;
    const uint32_t inv = gs_->geom_invocations;
    if (inv > W)
        fail("draw at call {}: {} geometry shader invocations do not fit a warp of {} lanes",
             pkt_.call_no, inv, W);
    if (gs_->geom_max_vertices == 0)
        fail("draw at call {}: the geometry shader emits no vertices (max_vertices = 0)",
             pkt_.call_no);
    geom_prims_per_warp_ = W / inv;
    gwarp_.prepare(*gs_, W);
    load_uniforms(gwarp_);
    gwarp_.sampler = &tex_;
    geom_out_.resize(W);
}

void DrawRun::store_rows(const isa::Program& p, const isa::Warp& w,
                         const std::vector<std::pair<uint32_t, uint32_t>>& lanes,
                         std::vector<uint32_t>& rows) {
    for (size_t l = 0; l < lanes.size(); ++l) {
        const size_t at = size_t(lanes[l].second) * isa::kPatchVertexDwords;
        if (rows.size() < at + isa::kPatchVertexDwords)
            rows.resize(at + isa::kPatchVertexDwords, 0);
        uint32_t* row = rows.data() + at;
        for (const auto& out : p.outputs) {
            if (out.builtin == isa::Builtin::Position) {
                for (int k = 0; k < 4; ++k)
                    row[isa::kPatchPositionSlot + uint32_t(k)] = w.reg(out.regs[size_t(k)])[l];
            } else if (out.builtin == isa::Builtin::PointSize) {
                row[isa::kPatchPointSizeSlot] = w.reg(out.regs[0])[l];
            } else if (out.builtin == isa::Builtin::ClipDistance) {
                for (size_t k = 0; k < out.regs.size() && k < isa::kMaxClipDistances; ++k)
                    row[isa::kPatchClipDistanceSlot + k] = w.reg(out.regs[k])[l];
            } else if (out.builtin == isa::Builtin::None) {
                for (uint32_t k = 0; k < out.locations; ++k)
                    for (uint32_t comp = 0; comp < out.components; ++comp) {
                        const uint32_t slot = (out.location + k) * 4 + out.component + comp;
                        if (slot < isa::kPatchUserLocations * 4)
                            row[slot] = w.reg(out.regs[k * out.components + comp])[l];
                    }
            }
        }
    }
}

size_t DrawRun::num_geometry_warps() const {
    return (geom_in_.size() + geom_prims_per_warp_ - 1) / geom_prims_per_warp_;
}

uint32_t DrawRun::geometry_warp_needs(size_t wi) const {
    uint32_t m = 0;
    const uint32_t nv = isa::geom_input_vertices(gs_->geom_input);
    const size_t first = wi * geom_prims_per_warp_,
                 last = std::min(geom_in_.size(), first + geom_prims_per_warp_);
    for (size_t p = first; p < last; ++p)
        for (uint32_t k = 0; k < nv; ++k) m = std::max(m, geom_in_[p].v[k]);
    return m;
}

void DrawRun::shade_geometry(size_t wi, isa::WarpTrace* trace) {
    const isa::Program& gs = *gs_;
    const uint32_t inv = gs.geom_invocations, nv = isa::geom_input_vertices(gs.geom_input);
    const size_t first = wi * geom_prims_per_warp_,
                 last = std::min(geom_in_.size(), first + geom_prims_per_warp_);
    const size_t n = last - first, lanes = n * inv;
    const std::vector<uint32_t>& rows = tes_ ? tes_rows_ : vs_out_;
    Counters& c = rec_.counters;
    isa::Warp& w = gwarp_;
    begin_warp(w, lanes, false, trace, tex_);
    // Each input primitive's vertices, in patch memory's layout.
    const uint32_t per_prim = nv * isa::kPatchVertexDwords;
    geom_in_mem_.assign(n * per_prim, 0);
    w.patch_in.fill(nullptr);
    w.patch_out.fill(nullptr);
    w.geom_out.fill(nullptr);
    w.patch_in_dwords = per_prim;
    for (size_t j = 0; j < n; ++j) {
        uint32_t* mem = geom_in_mem_.data() + j * per_prim;
        for (uint32_t k = 0; k < nv; ++k) {
            const size_t at = size_t(geom_in_[first + j].v[k]) * isa::kPatchVertexDwords;
            if (at + isa::kPatchVertexDwords <= rows.size())
                std::copy_n(rows.data() + at, isa::kPatchVertexDwords,
                            mem + size_t(k) * isa::kPatchVertexDwords);
        }
        for (uint32_t i = 0; i < inv; ++i) w.patch_in[j * inv + i] = mem;
    }
    for (size_t l = 0; l < lanes; ++l) {
        geom_out_[l].clear(gs.geom_max_vertices);
        w.geom_out[l] = &geom_out_[l];
    }
    for (const auto& in : gs.inputs) {
        uint32_t* r = w.reg(in.regs.at(0));
        for (size_t l = 0; l < lanes; ++l) {
            switch (in.builtin) {
                case isa::Builtin::InvocationId:
                    r[l] = uint32_t(l % inv);
                    break;
                case isa::Builtin::PrimitiveId:
                    r[l] = geom_in_[first + l / inv].primitive_id;
                    break;
                default:
                    fail("{}: input {} is not available to a geometry shader", gs.name, in.name);
            }
        }
    }
    for (const auto& out : gs.outputs)
        for (uint16_t r : out.regs) std::fill_n(w.reg(r), g_.cfg_.warp_width, 0u);
    isa::run(gs, w);
    w.trace = nullptr;
    w.patch_in_dwords = isa::kPatchDwords;
    w.geom_out.fill(nullptr);
    tex_.set_trace(nullptr);
    ++c.gs_warps;
    c.gs_invocations += lanes;
    c.gs_instructions += w.stats.warp_instructions.total();

    // The emitted vertices into the vertex store, and their strips into
    // primitives, lane by lane: input primitive order, then invocation order
    // (GL 4.6 §11.3.4.2).
    std::vector<Primitive>& prims = geom_prims_.at(wi);
    prims.clear();
    VertexStore& store = vstore_;
    std::vector<uint32_t> strip;
    // gl_PrimitiveID as each emitted vertex had it, for its primitives: the
    // provoking vertex's (GL 4.6 §11.3.4.5: the geometry shader's output
    // reaches the fragment shader).
    std::vector<std::pair<uint32_t, uint32_t>> pids;  // (vertex store id, value)
    auto pid_of = [&](uint32_t v) {
        for (const auto& [id, val] : pids)
            if (id == v) return val;
        return 0u;
    };
    for (size_t l = 0; l < lanes; ++l) {
        const isa::GeometryOut& o = geom_out_[l];
        c.gs_vertices += o.vertices;
        size_t at = 0;
        auto flush = [&] {
            if (strip.empty()) return;
            const uint32_t mode = gs.geom_output == isa::GeomOutput::Points ? GL_POINTS
                                  : gs.geom_output == isa::GeomOutput::LineStrip
                                      ? GL_LINE_STRIP
                                      : GL_TRIANGLE_STRIP;
            const size_t before = prims.size();
            assemble(mode, strip.data(), uint32_t(strip.size()), prims,
                     regs_[gcs::REG_PROVOKING_FIRST] != 0);
            c.gs_primitives += prims.size() - before;
            if (!pids.empty())
                for (size_t k = before; k < prims.size(); ++k)
                    prims[k].id = pid_of(prims[k].provoking);
            strip.clear();
            pids.clear();
        };
        for (uint32_t v = 0; v < o.vertices; ++v) {
            if (o.starts[v]) flush();
            const uint32_t id = store.add();
            for (const auto& out : gs.outputs) {
                const uint32_t* val = o.values.data() + at;
                at += out.regs.size();
                if (out.builtin == isa::Builtin::Position) {
                    float* clip = store.clip(id);
                    for (int k = 0; k < 4; ++k) clip[k] = std::bit_cast<float>(val[k]);
                } else if (out.builtin == isa::Builtin::PointSize) {
                    store.point_size(id) = std::bit_cast<float>(val[0]);
                } else if (out.builtin == isa::Builtin::ClipDistance) {
                    float* attr = store.attr(id) + isa::kClipDistanceVaryingSlot;
                    for (size_t k = 0; k < out.regs.size() && k < isa::kMaxClipDistances; ++k)
                        attr[k] = std::bit_cast<float>(val[k]);
                } else if (out.builtin == isa::Builtin::PrimitiveId) {
                    pids.emplace_back(id, val[0]);
                } else if (out.builtin == isa::Builtin::Layer ||
                           out.builtin == isa::Builtin::ViewportIndex) {
                    store.attr(
                        id)[isa::kLayerVaryingSlot + (out.builtin == isa::Builtin::ViewportIndex)] =
                        std::bit_cast<float>(val[0]);
                } else if (out.builtin == isa::Builtin::None) {
                    float* attr = store.attr(id);
                    for (uint32_t k = 0; k < out.locations; ++k)
                        for (uint32_t comp = 0; comp < out.components; ++comp)
                            attr[(out.location + k) * 4 + out.component + comp] =
                                std::bit_cast<float>(val[k * out.components + comp]);
                }
            }
            strip.push_back(id);
        }
        flush();
    }
}

void DrawRun::release_geometry(size_t wi) {
    if (wi != geom_released_)
        fail("internal error: geometry warp {} released before warp {}", wi, geom_released_);
    const std::vector<Primitive>& p = geom_prims_.at(wi);
    if (!discard_all_) prims_in_.insert(prims_in_.end(), p.begin(), p.end());
    std::vector<Primitive>().swap(geom_prims_[wi]);
    ++geom_released_;
}

}  // namespace gpusim::func
