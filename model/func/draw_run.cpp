// A draw through the functional pipeline: vertex fetch and the post-transform cache, vertex
// shading, primitive assembly, clipping and rasterization, fragment warps handed out in order, and
// the draw's record.

#include "func/pipeline.hpp"

#include <GLES2/gl2.h>
#include <GLES2/gl2ext.h>
#include <GLES3/gl32.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <deque>
#include <unordered_map>

#include "common/error.hpp"
#include "func/surface_ops.hpp"
#include "func/texel.hpp"

namespace gpusim::func {

using namespace gcs;

namespace {
// glPolygonMode's modes (desktop GL; not in the ES headers).
constexpr uint32_t kPolygonPoint = 0x1B00, kPolygonLine = 0x1B01;
}  // namespace

// ---- vertex fetch -------------------------------------------------------

namespace {

float normalize_signed(int64_t v, int bits) {
    return std::max(static_cast<float>(v) / static_cast<float>((int64_t(1) << (bits - 1)) - 1),
                    -1.0f);
}

}  // namespace

void DrawRun::fetch_attribute(uint32_t a, uint32_t index, uint32_t instance, uint32_t out[4],
                              bool integer, Counters& c) {
    const RegisterFile& regs = regs_;
    const uint32_t one = integer ? 1u : f32_bits(1.0f);
    out[0] = out[1] = out[2] = 0;
    out[3] = one;
    if (!(regs[REG_ATTRIB_ENABLE_MASK] & (1u << a))) {
        for (int k = 0; k < 4; ++k) out[k] = regs[attrib_reg(a, AttribReg(ATTRIB_CONST_X + k))];
        return;
    }
    const uint64_t addr = uint64_t(regs[attrib_reg(a, ATTRIB_ADDR_LO)]) |
                          uint64_t(regs[attrib_reg(a, ATTRIB_ADDR_HI)]) << 32;
    const uint32_t fmt = regs[attrib_reg(a, ATTRIB_FORMAT)];
    const uint32_t stride = regs[attrib_reg(a, ATTRIB_STRIDE)];
    const uint32_t divisor = regs[attrib_reg(a, ATTRIB_DIVISOR)];
    const uint32_t type = fmt & 0xffff, comps = (fmt >> 16) & 7;
    const bool norm = (fmt >> 19) & 1, int_attr = (fmt >> 20) & 1;
    const uint32_t element = divisor ? instance / divisor : index;
    const uint64_t base = addr + uint64_t(element) * stride;
    ++c.attribute_fetches;
    const uint32_t size = gcs::gl_type_bytes(type);
    if (!size) fail("vertex attribute {}: type 0x{:x} is not one an attribute can have", a, type);
    const uint32_t bytes = gcs::attribute_bytes(type, comps);
    if (!g_.mem_.contains(base, bytes)) return;  // reads outside memory see zeros
    const uint8_t* p = g_.mem_.at(base, bytes);
    if (gcs::gl_type_packed(type)) {
        // GL 4.6 §10.3.5 and Table 10.5: x in bits 0-9, y 10-19, z 20-29,
        // w 30-31; signed components normalize as max(c / (2^(b-1) - 1), -1).
        uint32_t word;
        std::memcpy(&word, p, 4);
        const bool sgn = type == GL_INT_2_10_10_10_REV;
        const int bits[4] = {10, 10, 10, 2};
        for (int k = 0, shift = 0; k < 4; shift += bits[k], ++k) {
            const uint32_t raw = (word >> shift) & ((1u << bits[k]) - 1);
            const int64_t iv =
                sgn && (raw >> (bits[k] - 1)) ? int64_t(raw) - (int64_t(1) << bits[k]) : raw;
            const float fv = !norm ? float(iv)
                             : sgn ? normalize_signed(iv, bits[k])
                                   : float(double(iv) / double((1u << bits[k]) - 1));
            out[k] = f32_bits(fv);
        }
        return;
    }
    for (uint32_t k = 0; k < comps && k < 4; ++k) {
        const uint8_t* q = p + k * size;
        int64_t iv = 0;
        float fv = 0;
        bool is_int_value = true;
        switch (type) {
            case GL_BYTE:
                iv = static_cast<int8_t>(q[0]);
                break;
            case GL_UNSIGNED_BYTE:
                iv = q[0];
                break;
            case GL_SHORT: {
                int16_t v;
                std::memcpy(&v, q, 2);
                iv = v;
                break;
            }
            case GL_UNSIGNED_SHORT: {
                uint16_t v;
                std::memcpy(&v, q, 2);
                iv = v;
                break;
            }
            case GL_INT: {
                int32_t v;
                std::memcpy(&v, q, 4);
                iv = v;
                break;
            }
            case GL_UNSIGNED_INT: {
                uint32_t v;
                std::memcpy(&v, q, 4);
                iv = v;
                break;
            }
            case GL_FIXED: {
                int32_t v;
                std::memcpy(&v, q, 4);
                fv = static_cast<float>(v) / 65536.0f;
                is_int_value = false;
                break;
            }
            case GL_HALF_FLOAT:
            case GL_HALF_FLOAT_OES: {
                uint16_t v;
                std::memcpy(&v, q, 2);
                fv = half_to_float(v);
                is_int_value = false;
                break;
            }
            case 0x140A: {  // GL_DOUBLE: converted to float (GL 4.6 §10.2.1)
                double v;
                std::memcpy(&v, q, 8);
                fv = static_cast<float>(v);
                is_int_value = false;
                break;
            }
            default: {  // GL_FLOAT
                std::memcpy(&fv, q, 4);
                is_int_value = false;
                break;
            }
        }
        if (integer && int_attr) {
            out[k] = static_cast<uint32_t>(iv);
            continue;
        }
        if (is_int_value) {
            // ES 3.2 §10.3.5: normalized values map to [0, 1] or [-1, 1].
            const bool sgn = type == GL_BYTE || type == GL_SHORT || type == GL_INT;
            const int bits = int(size) * 8;
            if (norm)
                fv = sgn ? normalize_signed(iv, bits)
                         : static_cast<float>(double(iv) / double((uint64_t(1) << bits) - 1));
            else
                fv = static_cast<float>(iv);
        }
        out[k] = f32_bits(fv);
    }
}

void DrawRun::attribute_addresses(size_t batch,
                                  std::vector<std::pair<uint64_t, uint32_t>>& out) const {
    out.clear();
    const VertexBatch& b = batches_.at(batch);
    for_each_array(regs_, [&](uint64_t addr, uint32_t bytes, uint32_t stride, uint32_t divisor) {
        for (const auto& [index, id] : b.lanes)
            out.emplace_back(addr + uint64_t(divisor ? b.instance / divisor : index) * stride,
                             bytes);
    });
}

template <typename Fn>
void DrawRun::for_each_array(const RegisterFile& regs, Fn&& fn) const {
    for (const auto& in : vs_->inputs) {
        if (in.builtin != isa::Builtin::None) continue;
        for (uint32_t k = 0; k < in.locations; ++k) {
            const uint32_t a = in.location + k;
            if (a >= kMaxAttribs || !(regs[REG_ATTRIB_ENABLE_MASK] & (1u << a))) continue;
            const uint32_t fmt = regs[attrib_reg(a, ATTRIB_FORMAT)];
            fn(uint64_t(regs[attrib_reg(a, ATTRIB_ADDR_LO)]) |
                   uint64_t(regs[attrib_reg(a, ATTRIB_ADDR_HI)]) << 32,
               gcs::attribute_bytes(fmt & 0xffff, (fmt >> 16) & 7),
               regs[attrib_reg(a, ATTRIB_STRIDE)], regs[attrib_reg(a, ATTRIB_DIVISOR)]);
        }
    }
}

// ---- the draw ---------------------------------------------------------------

DrawRun::DrawRun(FunctionalGpu& g, const DrawPkt& d)
    : g_(g),
      pkt_(d),
      regs_(g.regs_),
      targets_(g.targets_),
      more_targets_(g.more_targets_),
      tex_(g.tex_),
      rop_(g.mem_, g.hiz_),
      clipper_(g.cfg_.guard_band),
      raster_(g.cfg_.subpixel_bits),
      vstore_(FunctionalGpu::take_spare(g.spare_stores_)),
      prims_(FunctionalGpu::take_spare(g.spare_prims_)) {
    tex_.reset_counters();
    tex_.set_trace(nullptr);
    ready_ = FunctionalGpu::take_spare(g.spare_quads_);
    early_pixels_ = FunctionalGpu::take_spare(g.spare_pixels_);
    const RegisterFile& regs = regs_;
    rec_.call_no = d.call_no;
    rec_.frame = g_.frame_index_;
    rec_.program = regs[REG_PROGRAM];
    rec_.mode = d.mode;
    rec_.count = d.count;
    rec_.instances = d.instances;
    Counters& c = rec_.counters;

    auto pit = g_.programs_.find(regs[REG_PROGRAM]);
    if (pit == g_.programs_.end())
        fail("draw at call {}: program {} was never defined", d.call_no, regs[REG_PROGRAM]);
    const shader::NativeProgram& np = *pit->second;
    vs_ = np.stage(shader::Stage::Vertex);
    fs_ = np.stage(shader::Stage::Fragment);
    tcs_ = np.stage(shader::Stage::TessControl);
    tes_ = np.stage(shader::Stage::TessEval);
    gs_ = np.stage(shader::Stage::Geometry);
    if (!vs_ || !fs_)
        fail("draw at call {}: program {} lacks a vertex or fragment shader", d.call_no,
             regs[REG_PROGRAM]);
    for (const isa::Instr& in : fs_->code) {
        if (in.op != isa::Op::IPA && in.op != isa::Op::IPAO && in.op != isa::Op::IPAS) continue;
        if (in.imm >= slot_index_.size()) slot_index_.resize(in.imm + 1, -1);
        if (slot_index_[in.imm] >= 0) continue;
        slot_index_[in.imm] = int32_t(ipa_slots_.size());
        ipa_slots_.push_back(in.imm);
    }
    if (tcs_ && !tes_)
        fail(
            "draw at call {}: program {} has a tessellation control shader and no evaluation "
            "shader",
            d.call_no, regs[REG_PROGRAM]);
    if ((d.mode == GL_PATCHES) != (tes_ != nullptr))
        fail(
            "draw at call {}: {} (GL 4.6 §10.1.15: patches are drawn by programs with tessellation "
            "shaders, and "
            "only patches)",
            d.call_no,
            d.mode == GL_PATCHES ? "GL_PATCHES without tessellation shaders"
                                 : "a program with tessellation shaders drawing other primitives");
    last_geometry_ = gs_ ? gs_ : tes_ ? tes_ : vs_;
    if (gs_) {
        check_geometry_input(*gs_, d.mode, tes_ != nullptr, tes_, d.call_no);
        setup_geometry();
    }

    for (isa::Warp* w : {&cwarp_, &ewarp_}) {
        load_uniforms(*w);
        w->sampler = &tex_;
    }
    prepare_workers(1);
    if (tes_) {
        ewarp_.prepare(*tes_, g_.cfg_.warp_width);
        patch_vertices_ = regs[REG_PATCH_VERTICES];
        if (patch_vertices_ == 0 || patch_vertices_ > isa::kPatchMaxVertices)
            fail("draw at call {}: {} vertices per patch (1 to {})", d.call_no, patch_vertices_,
                 isa::kPatchMaxVertices);
        if (tcs_) {
            cwarp_.prepare(*tcs_, g_.cfg_.warp_width);
            if (tcs_->tess_output_vertices > g_.cfg_.warp_width)
                fail(
                    "draw at call {}: an output patch of {} vertices does not fit a warp of {} "
                    "lanes",
                    d.call_no, tcs_->tess_output_vertices, g_.cfg_.warp_width);
            patches_per_warp_ = g_.cfg_.warp_width / tcs_->tess_output_vertices;
        } else {
            // No control shader: the tessellator takes the input patches as
            // they are, as many at a time as a control warp would hold.
            patches_per_warp_ = std::max<uint32_t>(1, g_.cfg_.warp_width / patch_vertices_);
            for (uint32_t k = 0; k < 4; ++k)
                default_outer_[k] = bits_f32(regs[REG_PATCH_DEFAULT_OUTER + k]);
            for (uint32_t k = 0; k < 2; ++k)
                default_inner_[k] = bits_f32(regs[REG_PATCH_DEFAULT_INNER + k]);
        }
        tess_.domain = tes_->tess_domain == isa::TessDomain::Quads      ? TessDomain::Quads
                       : tes_->tess_domain == isa::TessDomain::Isolines ? TessDomain::Isolines
                                                                        : TessDomain::Triangles;
        tess_.spacing =
            tes_->tess_spacing == isa::TessSpacing::FractionalOdd    ? TessSpacing::FractionalOdd
            : tes_->tess_spacing == isa::TessSpacing::FractionalEven ? TessSpacing::FractionalEven
                                                                     : TessSpacing::Equal;
        tess_.cw = tes_->tess_cw;
        tess_.point_mode = tes_->tess_point_mode;
    }

    RopState rs = RopState::from(regs, targets_);
    rs.more_color = more_targets_.color;
    rop_.set_state(rs);
    tests_ = rop_.tests_enabled();

    // The rasterizer's bounds: the viewport (which clipping would have cut
    // to), the scissor box and the render target; per viewport of the
    // array where the last vertex stage picks one (GL 4.6 §13.6.1).
    const RenderTargetsPkt& t = targets_;
    const SurfaceDesc& any = t.color.valid() ? t.color : t.depth.valid() ? t.depth : t.stencil;
    const uint32_t viewports =
        last_geometry_->output(isa::Builtin::ViewportIndex) ? kMaxViewports : 1;
    viewports_.clear();
    viewport_bounds_.clear();
    for (uint32_t i = 0; i < viewports; ++i) {
        auto reg = [&](ViewportReg r) { return regs[viewport_reg(i, r)]; };
        // Viewport 0's bounds are integers, the others' f32.
        auto bound = [&](ViewportReg r) {
            return i == 0 ? float(int32_t(reg(r))) : bits_f32(reg(r));
        };
        Viewport v{bound(VP_X),
                   bound(VP_Y),
                   bound(VP_W),
                   bound(VP_H),
                   bits_f32(reg(VP_DEPTH_NEAR)),
                   bits_f32(reg(VP_DEPTH_FAR)),
                   regs[REG_CLIP_DEPTH_ZERO_TO_ONE] != 0};
        // Mesa's state tracker flips the window-system framebuffer's y (st_atom_viewport.c).
        v.flip_height = regs[REG_SETUP_Y_DOWN] ? float(any.height) : 0.0f;
        // The pixels whose centres the viewport holds (all of whole-pixel bounds).
        auto first_pixel = [](float e) {
            return int32_t(std::clamp(std::ceil(e - 0.5f), -1e9f, 1e9f));
        };
        Rect b{std::max(first_pixel(v.x), 0), std::max(first_pixel(v.y), 0),
               std::min(first_pixel(v.x + v.w), int32_t(any.width)),
               std::min(first_pixel(v.y + v.h), int32_t(any.height))};
        if (reg(VP_SCISSOR_ENABLE)) {
            const int32_t sx = int32_t(reg(VP_SCISSOR_X)), sy = int32_t(reg(VP_SCISSOR_Y));
            b.x0 = std::max(b.x0, sx);
            b.y0 = std::max(b.y0, sy);
            b.x1 = std::min(b.x1, sx + int32_t(reg(VP_SCISSOR_W)));
            b.y1 = std::min(b.y1, sy + int32_t(reg(VP_SCISSOR_H)));
        }
        viewports_.push_back(v);
        viewport_bounds_.push_back(b);
    }
    viewport_ = 0;
    vp_ = viewports_[0];
    raster_.set_bounds(viewport_bounds_[0]);
    layers_ = 0;
    if (last_geometry_->output(isa::Builtin::Layer)) {
        for (const SurfaceDesc* sd : {&t.color, &t.depth, &t.stencil})
            if (sd->valid()) layers_ = std::max(layers_, sd->layers);
        for (const SurfaceDesc& sd : more_targets_.color)
            if (sd.valid()) layers_ = std::max(layers_, sd.layers);
    }
    samples_ = any.samples;
    grid_ = any.grid();
    // GL 4.6 §14.3.1.1: with GL_SAMPLE_SHADING, max(ceil(mss * samples), 1)
    // invocations per pixel at least; llvmpipe shades every sample once more
    // than one is asked for, as it does for a shader that uses gl_SampleID,
    // gl_SamplePosition or a sample-qualified input.
    per_sample_ = samples_ > 1 &&
                  (fs_->per_sample ||
                   std::ceil(bits_f32(regs[REG_MIN_SAMPLE_SHADING]) * float(samples_)) > 1.0f);
    raster_.set_samples(samples_);
    raster_.set_bottom_left(regs[REG_RASTER_BOTTOM_LEFT] != 0);
    raster_.set_setup_space(regs[REG_SETUP_Y_DOWN] ? int32_t(any.height) : 0,
                            regs[REG_PROVOKING_FIRST] != 0);
    raster_.set_legacy_points(regs[REG_POINT_LEGACY] != 0);
    early_z_ = FunctionalGpu::use_early_z(*fs_, regs);
    rec_.early_z = early_z_;
    cull_ = regs[REG_CULL_ENABLE] ? regs[REG_CULL_FACE] : 0;
    ccw_front_ = regs[REG_FRONT_FACE] == GL_CCW;
    poly_offset_ = regs[REG_POLY_OFFSET_ENABLE] & 7;
    discard_all_ = regs[REG_RASTERIZER_DISCARD] != 0;
    line_width_ = bits_f32(regs[REG_LINE_WIDTH]);
    polygon_mode_ = regs[REG_POLYGON_MODE];
    stipple_ = regs[REG_POLYGON_STIPPLE] != 0;
    line_stipple_ = regs[REG_LINE_STIPPLE];
    stipple_counter_ = 0;
    draw_mode_ = d.mode;
    const uint64_t edges_at =
        uint64_t(regs[REG_EDGE_FLAGS_ADDR_LO]) | uint64_t(regs[REG_EDGE_FLAGS_ADDR_HI]) << 32;
    edge_flag_count_ = edges_at ? regs[REG_EDGE_FLAGS_COUNT] : 0;
    edge_flags_ = edge_flag_count_ ? g_.mem_.at(edges_at, edge_flag_count_) : nullptr;
    for (uint32_t k = 0; k < 32; ++k) stipple_rows_[k] = regs[REG_POLYGON_STIPPLE_ROW + k];
    po_factor_ = bits_f32(regs[REG_POLY_OFFSET_FACTOR]);
    po_units_ = bits_f32(regs[REG_POLY_OFFSET_UNITS]);
    depth_r_ = t.depth.valid() ? depth_resolution(t.depth.format) : 0.0f;

    // Indices.
    std::vector<uint32_t> indices(d.count);
    if (d.index_size) {
        const uint8_t* ib = g_.mem_.at(d.index_address, uint64_t(d.count) * d.index_size);
        for (uint32_t i = 0; i < d.count; ++i) {
            if (d.index_size == 1)
                indices[i] = ib[i];
            else if (d.index_size == 2)
                indices[i] = uint32_t(ib[2 * i]) | uint32_t(ib[2 * i + 1]) << 8;
            else
                std::memcpy(&indices[i], ib + 4 * i, 4);
        }
    } else {
        for (uint32_t i = 0; i < d.count; ++i) indices[i] = d.first + i;
    }
    const uint32_t restart = d.index_size == 1 ? 0xffu : d.index_size == 2 ? 0xffffu : 0xffffffffu;
    const bool use_restart = d.index_size && regs[REG_PRIMITIVE_RESTART];

    uint32_t slots = 0;
    for (const auto& o : last_geometry_->outputs)
        if (o.builtin == isa::Builtin::None)
            slots = std::max(slots, (o.location + o.locations) * 4);
    // gl_ClipDistance rides with the varyings; the clipper clips where an
    // enabled one is negative (GL 4.6 §13.7).
    uint32_t user_planes = 0;
    if (last_geometry_->output(isa::Builtin::ClipDistance)) {
        slots = std::max(slots, isa::kClipDistanceVaryingSlot + isa::kMaxClipDistances);
        user_planes = regs[REG_CLIP_DISTANCE_ENABLE] & ((1u << isa::kMaxClipDistances) - 1);
    }
    clipper_.set_user_planes(user_planes, isa::kClipDistanceVaryingSlot);
    // Every slot the fragment shader reads is stored (zero where no stage
    // writes it: gl_Layer and gl_ViewportIndex), and the layer and viewport
    // the last stage writes.
    for (uint32_t s : ipa_slots_) slots = std::max(slots, s + 1);
    if (last_geometry_->output(isa::Builtin::Layer) ||
        last_geometry_->output(isa::Builtin::ViewportIndex))
        slots = std::max(slots, isa::kLayerVaryingSlot + 2);
    vstore_.reset(slots);

    // Vertex fetch with a FIFO post-transform cache: each miss is a vertex
    // to shade, batched by warp; each primitive refers to vertex ids.
    const uint32_t W = g_.cfg_.warp_width;
    uint32_t shaded = 0;
    for (uint32_t inst = 0; inst < d.instances; ++inst) {
        std::vector<uint32_t> refs(d.count, UINT32_MAX);
        std::deque<std::pair<uint32_t, uint32_t>> fifo;
        std::unordered_map<uint32_t, uint32_t> in_fifo;
        VertexBatch batch;
        batch.instance = inst;
        for (uint32_t i = 0; i < d.count; ++i) {
            const uint32_t idx = indices[i];
            if (use_restart && idx == restart) continue;
            auto hit = in_fifo.find(idx);
            if (hit != in_fifo.end()) {
                refs[i] = hit->second;
                ++c.vs_cache_hits;
                continue;
            }
            // Tessellated draws keep vertex shader outputs for the control
            // shader; the vertex store gets the evaluation shader's.
            // (The store grows once, after the loop, by the vertices shaded.)
            const uint32_t id = tes_ || gs_ ? vs_count_++ : shaded++;
            refs[i] = id;
            batch.lanes.emplace_back(idx, id);
            batch.max_id = id;
            if (g_.cfg_.vertex_cache) {
                fifo.emplace_back(idx, id);
                in_fifo[idx] = id;
                if (fifo.size() > g_.cfg_.vertex_cache) {
                    in_fifo.erase(fifo.front().first);
                    fifo.pop_front();
                }
            }
            if (batch.lanes.size() == W) {
                batches_.push_back(std::move(batch));
                batch = VertexBatch{};
                batch.instance = inst;
            }
        }
        if (!batch.lanes.empty()) batches_.push_back(std::move(batch));
        // Primitive assembly, split at restart indices.
        const size_t before = tes_ ? patches_.size() : prims_in_.size();
        if (tes_) {
            // Patches of patch_vertices_ vertices; a partial one at the end is
            // ignored (GL 4.6 §10.1.15).
            for (uint32_t pnum = 0; (pnum + 1) * patch_vertices_ <= d.count; ++pnum) {
                Patch pt;
                pt.first = uint32_t(patch_refs_.size());
                pt.primitive_id = pnum;
                bool complete = true;
                for (uint32_t k = 0; k < patch_vertices_; ++k) {
                    const uint32_t r = refs[pnum * patch_vertices_ + k];
                    complete = complete && r != UINT32_MAX;
                    patch_refs_.push_back(r);
                    pt.max_id = std::max(pt.max_id, r);
                }
                if (!complete) {
                    patch_refs_.resize(pt.first);
                    continue;
                }
                patches_.push_back(pt);
            }
            c.ia_primitives += patches_.size() - before;
            continue;
        }
        // Geometry shader inputs: gl_PrimitiveIDIn counts from 0 in each
        // instance, across restarts.
        const size_t geom_before = geom_in_.size();
        uint32_t primitive_id = 0;
        // gl_PrimitiveID without a geometry shader: the primitives of the
        // instance counted from 0, restarts included, as gl_PrimitiveIDIn
        // would be (GL 4.6 §11.3.4.5, §15.2.2).
        const size_t prims_before = prims_in_.size();
        uint32_t start = 0;
        for (uint32_t i = 0; i <= d.count; ++i) {
            if (i == d.count || refs[i] == UINT32_MAX) {
                if (i > start && gs_)
                    assemble_geometry_input(d.mode, refs.data() + start, i - start, primitive_id,
                                            inst, geom_in_);
                else if (i > start)
                    assemble(d.mode, refs.data() + start, i - start, prims_in_,
                             regs_[gcs::REG_PROVOKING_FIRST] != 0);
                start = i + 1;
            }
        }
        for (size_t k = prims_before; k < prims_in_.size(); ++k)
            prims_in_[k].id = uint32_t(k - prims_before);
        c.ia_primitives += prims_in_.size() - before + geom_in_.size() - geom_before;
    }
    c.ia_vertices = uint64_t(d.count) * d.instances;
    // Without later geometry stages each vertex's row is cleared by the
    // batch that shades it (shade_vertices), in parallel; with them the
    // vertex shader writes patch memory instead and the rows start as zeros.
    vstore_.size_base(shaded, tes_ || gs_);
    if (tes_ || gs_) vs_out_.assign(size_t(vs_count_) * isa::kPatchVertexDwords, 0);
    if (gs_) geom_prims_.resize(num_geometry_warps());
    if (tes_) {
        control_warps_ = (patches_.size() + patches_per_warp_ - 1) / patches_per_warp_;
        patch_out_.resize(patches_.size());
    }
    if (discard_all_) prims_in_.clear();
    note_memory(indices, use_restart ? restart : UINT32_MAX);
}

void DrawRun::note_memory(const std::vector<uint32_t>& indices, uint32_t restart) {
    const RegisterFile& regs = regs_;
    if (pkt_.index_size) reads_.add(pkt_.index_address, uint64_t(pkt_.count) * pkt_.index_size);
    // Each attribute the vertex shader reads: from the lowest element to the highest.
    uint32_t lo = UINT32_MAX, hi = 0;
    for (uint32_t i : indices) {
        if (i == restart) continue;
        lo = std::min(lo, i);
        hi = std::max(hi, i);
    }
    for_each_array(regs, [&](uint64_t addr, uint64_t bytes, uint64_t stride, uint32_t divisor) {
        const uint64_t first = divisor ? 0 : lo,
                       last = divisor ? (pkt_.instances - 1) / divisor : hi;
        if (first <= last) reads_.add(addr + first * stride, (last - first) * stride + bytes);
    });
    const uint64_t ua = uint64_t(regs[REG_UNIFORM_ADDR_LO]) | uint64_t(regs[REG_UNIFORM_ADDR_HI])
                                                                  << 32;
    reads_.add(ua, regs[REG_UNIFORM_SIZE]);
    for (uint32_t b = 0; b < kMaxUniformBlocks; ++b)
        reads_.add(uint64_t(regs[ubo_reg(b, UBO_ADDR_LO)]) | uint64_t(regs[ubo_reg(b, UBO_ADDR_HI)])
                                                                 << 32,
                   regs[ubo_reg(b, UBO_SIZE)]);
    tex_.bound_memory(reads_);
    auto target = [&](const SurfaceDesc& sd) {
        if (sd.valid()) writes_.add(sd.address, sd.bytes());
    };
    target(targets_.color);
    for (const auto& m : more_targets_.color) target(m);
    target(targets_.depth);
    target(targets_.stencil);
    // GL 4.6 §9.3.1: a feedback loop needs a texture the draw's programs
    // sample, not one merely bound to a unit.
    MemoryRanges sampled;
    for (const isa::Program* p : {vs_, tcs_, tes_, gs_, fs_})
        if (p)
            for (const isa::TexOperands& t : p->tex) tex_.bound_memory(t.slot, t.slots, sampled);
    feedback_ = sampled.overlaps(writes_);
}

// A warp about to run `lanes` lanes of a geometry stage (or quads' pixels).
void DrawRun::begin_warp(isa::Warp& w, size_t lanes, bool quads, isa::WarpTrace* trace,
                         TextureUnit& tex) {
    w.lanes = lanes >= 64 ? ~0ull : (1ull << lanes) - 1;
    w.helpers = 0;
    w.quads = quads;
    w.killed = 0;
    w.stats = {};
    w.trace = trace;
    tex.set_trace(trace);
}

void DrawRun::prepare_workers(uint32_t n, bool rop) {
    while (contexts_.size() < n) {
        auto ctx = std::make_unique<ShadeContext>();
        if (contexts_.empty()) {
            ctx->tex = &tex_;
            ctx->counters = &rec_.counters;
        } else {
            // The draw's texture bindings, with counters of its own.
            ctx->own_tex = std::make_unique<TextureUnit>(tex_);
            ctx->own_tex->reset_counters();
            ctx->tex = ctx->own_tex.get();
            ctx->counters = &ctx->own_counters;
        }
        for (isa::Warp* w : {&ctx->vwarp, &ctx->fwarp}) {
            load_uniforms(*w);
            w->sampler = ctx->tex;
        }
        ctx->vwarp.prepare(*vs_, g_.cfg_.warp_width);
        ctx->fwarp.prepare(*fs_, g_.cfg_.warp_width);
        contexts_.push_back(std::move(ctx));
    }
    for (size_t k = 1; rop && k < n; ++k)
        if (!contexts_[k]->own_rop) {
            contexts_[k]->own_rop = std::make_unique<Rop>(rop_);
            contexts_[k]->own_rop->reset_counters();
        }
}

void DrawRun::load_uniforms(isa::Warp& w) const {
    const RegisterFile& regs = regs_;
    const uint64_t uaddr = uint64_t(regs[REG_UNIFORM_ADDR_LO]) | uint64_t(regs[REG_UNIFORM_ADDR_HI])
                                                                     << 32;
    const uint32_t ubytes = regs[REG_UNIFORM_SIZE];
    w.uniforms = ubytes ? g_.mem_.at(uaddr, ubytes) : nullptr;
    w.uniform_bytes = ubytes;
    for (uint32_t b = 0; b < kMaxUniformBlocks && b < w.blocks.size(); ++b) {
        const uint64_t a =
            uint64_t(regs[ubo_reg(b, UBO_ADDR_LO)]) | uint64_t(regs[ubo_reg(b, UBO_ADDR_HI)]) << 32;
        const uint32_t n = regs[ubo_reg(b, UBO_SIZE)];
        const bool ok = n && g_.mem_.contains(a, n);
        w.blocks[b] = ok ? g_.mem_.at(a, n) : nullptr;
        w.block_bytes[b] = ok ? n : 0;
    }
}

void DrawRun::store_outputs(const isa::Program& p, const isa::Warp& w,
                            const std::vector<std::pair<uint32_t, uint32_t>>& lanes) {
    VertexStore& store = vstore_;
    for (const auto& out : p.outputs) {
        for (size_t l = 0; l < lanes.size(); ++l) {
            const uint32_t id = lanes[l].second;
            if (out.builtin == isa::Builtin::Position) {
                float* clip = store.clip(id);
                for (int k = 0; k < 4; ++k)
                    clip[k] = std::bit_cast<float>(w.reg(out.regs[size_t(k)])[l]);
            } else if (out.builtin == isa::Builtin::PointSize) {
                store.point_size(id) = std::bit_cast<float>(w.reg(out.regs[0])[l]);
            } else if (out.builtin == isa::Builtin::ClipDistance) {
                float* attr = store.attr(id) + isa::kClipDistanceVaryingSlot;
                for (size_t k = 0; k < out.regs.size() && k < isa::kMaxClipDistances; ++k)
                    attr[k] = std::bit_cast<float>(w.reg(out.regs[k])[l]);
            } else if (out.builtin == isa::Builtin::Layer ||
                       out.builtin == isa::Builtin::ViewportIndex) {
                store.attr(
                    id)[isa::kLayerVaryingSlot + (out.builtin == isa::Builtin::ViewportIndex)] =
                    std::bit_cast<float>(w.reg(out.regs[0])[l]);
            } else if (out.builtin == isa::Builtin::None) {
                float* attr = store.attr(id);
                for (uint32_t k = 0; k < out.locations; ++k)
                    for (uint32_t comp = 0; comp < out.components; ++comp)
                        attr[(out.location + k) * 4 + out.component + comp] =
                            std::bit_cast<float>(w.reg(out.regs[k * out.components + comp])[l]);
            }
        }
    }
}

float DrawRun::point_size(uint32_t vertex) {
    return regs_[REG_PROGRAM_POINT_SIZE] && last_geometry_->output(isa::Builtin::PointSize)
               ? vstore_.point_size(vertex)
               : bits_f32(regs_[REG_POINT_SIZE]);
}

DrawRun::~DrawRun() {
    g_.spare_stores_.push_back(std::move(vstore_));
    prims_.clear();
    g_.spare_prims_.push_back(std::move(prims_));
    ready_.clear();
    g_.spare_quads_.push_back(std::move(ready_));
    early_pixels_.clear();
    g_.spare_pixels_.push_back(std::move(early_pixels_));
}

uint32_t DrawRun::warp_width() const {
    return g_.cfg_.warp_width;
}
const gcs::SurfaceDesc& DrawRun::color_target(uint32_t t) const {
    return t == 0 ? targets_.color : more_targets_.color.at(t - 1);
}

void DrawRun::shade_vertices(size_t bi, isa::WarpTrace* trace, uint32_t worker) {
    const VertexBatch& batch = batches_.at(bi);
    const isa::Program& vs = *vs_;
    const uint32_t W = g_.cfg_.warp_width;
    ShadeContext& ctx = *contexts_.at(worker);
    Counters& c = *ctx.counters;
    isa::Warp& w = ctx.vwarp;
    begin_warp(w, batch.lanes.size(), false, trace, *ctx.tex);
    for (const auto& in : vs.inputs) {
        if (in.builtin == isa::Builtin::VertexIndex || in.builtin == isa::Builtin::InstanceIndex) {
            uint32_t* r = w.reg(in.regs.at(0));
            for (size_t l = 0; l < batch.lanes.size(); ++l)
                r[l] =
                    in.builtin == isa::Builtin::VertexIndex ? batch.lanes[l].first : batch.instance;
            continue;
        }
        if (in.builtin != isa::Builtin::None) continue;
        for (uint32_t k = 0; k < in.locations; ++k) {
            for (size_t l = 0; l < batch.lanes.size(); ++l) {
                uint32_t v[4];
                fetch_attribute(in.location + k, batch.lanes[l].first, batch.instance, v,
                                in.is_integer, c);
                for (uint32_t comp = 0; comp < in.components; ++comp)
                    w.reg(in.regs[k * in.components + comp])[l] = v[in.component + comp];
            }
        }
    }
    for (const auto& out : vs.outputs)
        for (uint16_t r : out.regs) std::fill_n(w.reg(r), W, 0u);
    isa::run(vs, w);
    w.trace = nullptr;
    ctx.tex->set_trace(nullptr);
    ++c.vs_warps;
    c.vs_invocations += batch.lanes.size();
    g_.account_shader(w.stats, true, c);
    if (!tes_ && !gs_) {
        for (const auto& lane : batch.lanes) vstore_.zero_row(lane.second);
        store_outputs(vs, w, batch.lanes);
        return;
    }
    // For the control or geometry shader: patch-memory layout (isa.hpp).
    store_rows(vs, w, batch.lanes, vs_out_);
}

uint32_t DrawRun::primitive_needs(size_t k) const {
    const Primitive& p = prims_in_.at(k);
    uint32_t m = p.v[0];
    for (uint32_t i = 1; i < p.count; ++i) m = std::max(m, p.v[i]);
    return m;
}

// GL 2.1 §3.5.2: "If the stipple bit is zero, the fragment is discarded";
// the bit is that of x mod 32 in row y mod 32 (window coordinates, y up).
// Quads from `first` lose the pixels the pattern drops, and quads left with
// none are dropped.
void DrawRun::stipple(std::vector<Quad>& quads, size_t first) const {
    size_t out = first;
    for (size_t k = first; k < quads.size(); ++k) {
        Quad q = quads[k];
        for (uint32_t px = 0; px < 4; ++px) {
            const int32_t x = q.x + int32_t(px & 1), y = q.y + int32_t(px >> 1);
            if ((stipple_rows_[uint32_t(y) & 31] >> (uint32_t(x) & 31)) & 1) continue;
            q.cover = uint8_t(q.cover & ~(1u << px));
            q.smask[px] = 0;
        }
        if (q.cover) quads[out++] = q;
    }
    quads.resize(out);
}

// GL 2.1 §3.4.2: "a fragment is produced only if the bit b [= floor(s / r)
// mod 16] of the pattern is 1", s counting the fragments from the line's
// start along its major axis (the same for every fragment across a wide
// line); the counter then moves on by the segment's max(|dx|, |dy|), and
// a fragment's s is its integer part plus the fragment's own count, as
// Mesa's draw module (draw_pipe_stipple.c) counts a strip's segments.
void DrawRun::line_stipple(std::vector<Quad>& quads, size_t first, const WindowVertex& a,
                           const WindowVertex& b) {
    const float dx = b.x - a.x, dy = b.y - a.y;
    const bool x_major = std::fabs(dx) >= std::fabs(dy);
    const uint32_t factor = std::max<uint32_t>(1, (line_stipple_ >> 16) & 0x1ff);
    const uint32_t pattern = line_stipple_ & 0xffff;
    size_t out = first;
    for (size_t k = first; k < quads.size(); ++k) {
        Quad q = quads[k];
        for (uint32_t px = 0; px < 4; ++px) {
            if (!(q.cover & (1u << px))) continue;
            const float c = x_major ? float(q.x + int32_t(px & 1)) + 0.5f - a.x
                                    : float(q.y + int32_t(px >> 1)) + 0.5f - a.y;
            const auto s = uint32_t(stipple_counter_) + uint32_t(std::floor(std::fabs(c)));
            if ((pattern >> ((s / factor) % 16)) & 1) continue;
            q.cover = uint8_t(q.cover & ~(1u << px));
            q.smask[px] = 0;
        }
        if (q.cover) quads[out++] = q;
    }
    quads.resize(out);
    stipple_counter_ += std::max(std::fabs(dx), std::fabs(dy));
}

void DrawRun::select_layer_and_viewport(const Primitive& p, uint32_t& layer) {
    layer = 0;
    if (layers_ == 0 && viewports_.size() == 1) return;
    const float* prov = vstore_.attr(p.provoking);
    if (layers_)
        layer = std::min(std::bit_cast<uint32_t>(prov[isa::kLayerVaryingSlot]), layers_ - 1);
    if (viewports_.size() > 1) {
        uint32_t v = std::bit_cast<uint32_t>(prov[isa::kLayerVaryingSlot + 1]);
        if (v >= viewports_.size()) v = 0;
        if (v != viewport_) {
            viewport_ = v;
            vp_ = viewports_[v];
            raster_.set_bounds(viewport_bounds_[v]);
        }
    }
}

size_t DrawRun::primitive(size_t k) {
    const Primitive& p = prims_in_.at(k);
    Counters& c = rec_.counters;
    ++c.c_invocations;
    uint32_t layer = 0;
    select_layer_and_viewport(p, layer);
    rop_.select_layer(layer);
    // The rasterizer appends the primitive's quads to the ready list; the
    // tests below keep those that pass, in place.
    std::vector<Quad>& fresh = ready_;
    const size_t start = ready_.size();
    const size_t prims_before = prims_.size();
    if (p.count == 3) {
        tris_.clear();
        tri_edges_.clear();
        bool front = true;
        const uint8_t edges = p.id < edge_flag_count_ ? edge_flags_[p.id] & 7 : 7;
        clipper_.triangle(vstore_, p, vp_, ccw_front_, cull_, tris_, front, edges, &tri_edges_);
        c.c_primitives += tris_.size();
        for (size_t ti = 0; ti < tris_.size(); ++ti) {
            const auto& t = tris_[ti];
            const uint8_t boundary = tri_edges_[ti];
            // GL 4.6 §14.6.4: after culling, a triangle in polygon mode
            // GL_LINE is rasterized as its three edges, in GL_POINT as its
            // vertices; they keep its facing.
            const size_t before = prims_.size();
            // Only the boundary edges (GL 2.1 §3.5.4: "edges flagged as
            // boundary edges are drawn"; in point mode, "vertices ... marked
            // as the start of a boundary edge").
            if (polygon_mode_ == kPolygonLine) {
                stipple_counter_ = 0;  // each polygon's outline starts the pattern
                for (int e = 0; e < 3; ++e) {
                    if (!((boundary >> e) & 1)) continue;
                    const size_t first = fresh.size();
                    const WindowVertex &a = t[size_t(e)], &b = t[size_t((e + 1) % 3)];
                    raster_.line(a, b, line_width_, p.provoking, prims_, fresh);
                    if (line_stipple_) line_stipple(fresh, first, a, b);
                }
            } else if (polygon_mode_ == kPolygonPoint) {
                // Flat inputs are the triangle's provoking vertex's (GL 4.6
                // §14.6.4: the mode changes rasterization only).
                for (size_t k = 0; k < 3; ++k)
                    if ((boundary >> k) & 1)
                        raster_.point(t[k], point_size(t[k].id), prims_, fresh, p.provoking);
            } else {
                const size_t first = fresh.size();
                raster_.triangle(t, front, p.provoking, prims_, fresh);
                if (stipple_) stipple(fresh, first);
            }
            // GL 4.6 §14.6.5: polygon offset, enabled for the mode the
            // triangle is drawn in, from the triangle's own depth slope
            // (lines and points drawn as such are never offset). In line and
            // point mode Mesa's draw module offsets the triangle's vertices
            // before it draws the edges (draw_pipe_offset.c).
            const uint32_t mode_bit = polygon_mode_ == kPolygonLine    ? 2u
                                      : polygon_mode_ == kPolygonPoint ? 4u
                                                                       : 1u;
            const bool offset = (poly_offset_ & mode_bit) != 0;
            // m * factor + r * units, m the larger depth slope.
            auto polygon_offset = [&](float dzdx, float dzdy) {
                return po_factor_ * std::max(std::fabs(dzdx), std::fabs(dzdy)) +
                       po_units_ * depth_r_;
            };
            float outline_offset = 0;
            if (offset && mode_bit != 1) {
                // The triangle's own slope: its edges are not the plane.
                const float ex = t[0].x - t[2].x, ey = t[0].y - t[2].y, ez = t[0].z - t[2].z;
                const float fx = t[1].x - t[2].x, fy = t[1].y - t[2].y, fz = t[1].z - t[2].z;
                const float inv_det = 1.0f / (ex * fy - ey * fx);
                outline_offset =
                    polygon_offset((ey * fz - ez * fy) * inv_det, (ez * fx - ex * fz) * inv_det);
                if (!std::isfinite(outline_offset)) outline_offset = po_units_ * depth_r_;
            }
            for (size_t j = before; j < prims_.size(); ++j) {
                RasterPrim& rp = prims_[j];
                rp.front = front;
                rp.offset = offset;
                if (offset)
                    rp.z_offset = mode_bit == 1 ? polygon_offset(rp.dzdx, rp.dzdy) : outline_offset;
            }
        }
    } else if (p.count == 2) {
        WindowVertex w[2];
        // The stipple counter starts again with each independent line and
        // each strip or loop (its first segment).
        if (line_stipple_ && (p.id == 0 || draw_mode_ == GL_LINES || draw_mode_ == 0x000A))
            stipple_counter_ = 0;
        if (clipper_.line(vstore_, p, vp_, w)) {
            ++c.c_primitives;
            const size_t first = fresh.size();
            raster_.line(w[0], w[1], line_width_, p.provoking, prims_, fresh);
            if (line_stipple_) line_stipple(fresh, first, w[0], w[1]);
        }
    } else {
        WindowVertex w;
        if (clipper_.point(vstore_, p, vp_, w)) {
            ++c.c_primitives;
            raster_.point(w, point_size(p.v[0]), prims_, fresh);
        }
    }
    for (size_t j = prims_before; j < prims_.size(); ++j) {
        prims_[j].primitive_id = p.id;
        prims_[j].layer = layer;
    }
    // Polygon offset, hierarchical Z and the early tests, in order.
    early_pixels_.clear();
    size_t kept = start;
    for (size_t i = start; i < ready_.size(); ++i) {
        Quad q = ready_[i];
        const RasterPrim& rp = prims_[q.prim];
        if (rp.offset)
            for (float& z : q.z) z = std::clamp(z + rp.z_offset, 0.0f, 1.0f);
        if (tests_ && !fs_->writes_depth) {
            float zmin = 1.0f, zmax = 0.0f;
            for (uint32_t k = 0; k < 4; ++k)
                for (uint32_t s = 0; s < samples_; ++s)
                    if (q.smask[k] >> s & 1) {
                        const float z = samples_ == 1 ? q.z[k] : sample_z(q, k, s);
                        zmin = std::min(zmin, z);
                        zmax = std::max(zmax, z);
                    }
            // The hierarchical Z's tiles are 8x8 sample slots.
            if (!rop_.hiz_may_pass(q.x * int32_t(grid_.x), q.y * int32_t(grid_.y), zmin, zmax))
                continue;
        }
        if (early_z_ && tests_) {
            for (uint32_t k = 0; k < 4; ++k) {
                if (!(q.cover & (1u << k))) continue;
                const int32_t x = q.x + int32_t(k & 1), y = q.y + int32_t(k >> 1);
                for (uint32_t s = 0; s < samples_; ++s) {
                    if (!(q.smask[k] >> s & 1)) continue;
                    const auto [sx, sy] = grid_.slot(x, y, s);
                    ++c.early_z_tests;
                    early_pixels_.emplace_back(sx, sy);
                    if (!rop_.depth_stencil(sx, sy, samples_ == 1 ? q.z[k] : sample_z(q, k, s),
                                            rp.front)) {
                        q.smask[k] &= uint8_t(~(1u << s));
                        ++c.early_z_kills;
                    }
                }
                if (!q.smask[k]) q.cover &= uint8_t(~(1u << k));
            }
            if (!q.cover) continue;
        }
        ready_[kept++] = q;
    }
    ready_.resize(kept);
    if (per_sample_) {
        // Each quad once per sample: its pixels' coverage of that sample alone.
        sample_quads_.clear();
        for (size_t i = start; i < kept; ++i)
            for (uint32_t s = 0; s < samples_; ++s) {
                Quad q = ready_[i];
                q.cover = 0;
                for (uint32_t k = 0; k < 4; ++k) {
                    q.smask[k] &= uint8_t(1u << s);
                    if (q.smask[k]) q.cover |= uint8_t(1u << k);
                }
                if (!q.cover) continue;
                q.sample = uint8_t(s);
                sample_quads_.push_back(q);
            }
        ready_.resize(start);
        ready_.insert(ready_.end(), sample_quads_.begin(), sample_quads_.end());
        kept = ready_.size();
    }
    const size_t added = kept - start;
    quads_total_ += added;
    return added;
}

const RasterStats& DrawRun::raster_stats() const {
    return raster_.stats();
}
const RopCounters& DrawRun::rop_counters() const {
    return rop_.counters();
}
const ClipStats& DrawRun::clip_stats() const {
    return clipper_.stats();
}

bool DrawRun::next_fragment_warp(FragmentWarp& w, bool flush, size_t quads_allowed) {
    const size_t per_warp = g_.cfg_.warp_width / 4;
    const size_t allowed = quads_allowed > quads_taken_ ? quads_allowed - quads_taken_ : 0;
    const size_t avail = std::min(ready_.size() - ready_at_, allowed);
    if (avail == 0 || (!flush && avail < per_warp)) return false;
    const size_t n = std::min(avail, per_warp);
    w.sequence = next_sequence_++;
    w.quads.assign(ready_.begin() + long(ready_at_), ready_.begin() + long(ready_at_ + n));
    w.shaded = false;
    w.prims.captured = false;
    ready_at_ += n;
    quads_taken_ += n;
    if (ready_at_ == ready_.size()) {
        ready_.clear();
        ready_at_ = 0;
    }
    return true;
}

void DrawRun::finish() {
    Counters& c = rec_.counters;
    for (size_t k = 1; k < contexts_.size(); ++k) {
        c.add(contexts_[k]->own_counters);
        tex_.add_counters(contexts_[k]->own_tex->counters());
        if (contexts_[k]->own_rop) rop_.add_counters(contexts_[k]->own_rop->counters());
    }
    if (ahead_rop_) {
        c.add(ahead_counters_);
        rop_.add_counters(ahead_rop_->counters());
    }
    for (size_t p = 0; p < part_rops_.size(); ++p) {
        c.add(part_counters_[p]);
        rop_.add_counters(part_rops_[p]->counters());
    }
    const ClipStats& cs = clipper_.stats();
    c.c_clipped = cs.clipped;
    c.c_rejected = cs.rejected;
    c.c_culled = cs.culled;
    const RasterStats& rst = raster_.stats();
    c.rs_triangles = rst.triangles;
    c.rs_tiles = rst.tiles;
    c.rs_quads = rst.quads;
    c.rs_pixels = rst.pixels;
    c.rs_samples = rst.samples;
    const RopCounters& rc = rop_.counters();
    c.hiz_tests = rc.hiz_tests;
    c.hiz_rejects = rc.hiz_rejects;
    c.depth_pass = rc.depth_pass;
    c.depth_fail = rc.depth_fail;
    c.depth_ties = rc.depth_ties;
    c.stencil_pass = rc.stencil_pass;
    c.stencil_fail = rc.stencil_fail;
    c.pixels_written = rc.pixels_written;
    c.pixels_blended = rc.blended;
    const TextureCounters& tc = tex_.counters();
    c.tex_requests = tc.requests;
    c.tex_shadow_compares = tc.shadow_compares;
    c.tex_shadow_passes = tc.shadow_passes;
    c.tex_nearest_lookups = tc.lookups[size_t(FilterMode::Nearest)];
    c.tex_bilinear_lookups = tc.lookups[size_t(FilterMode::Bilinear)];
    c.tex_trilinear_lookups = tc.lookups[size_t(FilterMode::Trilinear)];
    c.tex_anisotropic_lookups = tc.lookups[size_t(FilterMode::Anisotropic)];
    c.tex_nearest_texels = tc.texels[size_t(FilterMode::Nearest)];
    c.tex_bilinear_texels = tc.texels[size_t(FilterMode::Bilinear)];
    c.tex_trilinear_texels = tc.texels[size_t(FilterMode::Trilinear)];
    c.tex_anisotropic_texels = tc.texels[size_t(FilterMode::Anisotropic)];
    c.tex_anisotropic_probes = tc.probes[size_t(FilterMode::Anisotropic)];
    g_.record(std::move(rec_));
}

}  // namespace gpusim::func
