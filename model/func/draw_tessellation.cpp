// A tessellated draw's stages: control warps over patch memory, the primitive generator per patch,
// and evaluation batches of domain points.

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

uint32_t DrawRun::control_warp_needs(size_t w) const {
    uint32_t m = 0;
    const size_t first = w * patches_per_warp_,
                 last = std::min(patches_.size(), first + patches_per_warp_);
    for (size_t p = first; p < last; ++p) m = std::max(m, patches_[p].max_id);
    return m;
}

void DrawRun::shade_control(size_t wi, isa::WarpTrace* trace) {
    if (!tcs_) return pass_patches(wi);
    const isa::Program& tcs = *tcs_;
    const uint32_t ov = tcs.tess_output_vertices;
    const size_t first = wi * patches_per_warp_,
                 last = std::min(patches_.size(), first + patches_per_warp_);
    const size_t n = last - first;
    Counters& c = rec_.counters;
    isa::Warp& w = cwarp_;
    const size_t lanes = n * ov;
    begin_warp(w, lanes, false, trace, tex_);
    // Each patch's input: its vertices' vertex shader outputs.
    control_in_.assign(n * isa::kPatchDwords, 0);
    w.patch_in.fill(nullptr);
    w.patch_out.fill(nullptr);
    for (size_t j = 0; j < n; ++j) {
        const Patch& pt = patches_[first + j];
        uint32_t* in = control_in_.data() + j * isa::kPatchDwords;
        for (uint32_t k = 0; k < patch_vertices_; ++k)
            std::copy_n(
                vs_out_.data() + size_t(patch_refs_[pt.first + k]) * isa::kPatchVertexDwords,
                isa::kPatchVertexDwords, in + size_t(k) * isa::kPatchVertexDwords);
        patch_out_[first + j].assign(isa::kPatchDwords, 0);
        for (uint32_t k = 0; k < ov; ++k) {
            w.patch_in[j * ov + k] = in;
            w.patch_out[j * ov + k] = patch_out_[first + j].data();
        }
    }
    for (const auto& in : tcs.inputs) {
        uint32_t* r = w.reg(in.regs.at(0));
        for (size_t l = 0; l < lanes; ++l) {
            const Patch& pt = patches_[first + l / ov];
            switch (in.builtin) {
                case isa::Builtin::InvocationId:
                    r[l] = uint32_t(l % ov);
                    break;
                case isa::Builtin::PrimitiveId:
                    r[l] = pt.primitive_id;
                    break;
                case isa::Builtin::PatchVertices:
                    r[l] = patch_vertices_;
                    break;
                default:
                    fail("{}: input {} is not available to a tessellation control shader", tcs.name,
                         in.name);
            }
        }
    }
    isa::run(tcs, w);
    w.trace = nullptr;
    tex_.set_trace(nullptr);
    ++c.tcs_warps;
    c.tcs_invocations += lanes;
    c.tcs_instructions += w.stats.warp_instructions.total();
}

void DrawRun::pass_patches(size_t wi) {
    // With no tessellation control shader (desktop GL), the input patch
    // goes to the primitive generator as it is, at the default levels of
    // glPatchParameterfv (GL 4.6 §10.1.15, §11.2.2); the evaluation shader
    // reads its vertices, and gl_TessLevelOuter/Inner read those levels.
    const size_t first = wi * patches_per_warp_,
                 last = std::min(patches_.size(), first + patches_per_warp_);
    for (size_t p = first; p < last; ++p) {
        const Patch& pt = patches_[p];
        std::vector<uint32_t>& out = patch_out_[p];
        out.assign(isa::kPatchDwords, 0);
        for (uint32_t k = 0; k < patch_vertices_; ++k)
            std::copy_n(
                vs_out_.data() + size_t(patch_refs_[pt.first + k]) * isa::kPatchVertexDwords,
                isa::kPatchVertexDwords, out.data() + size_t(k) * isa::kPatchVertexDwords);
        for (uint32_t k = 0; k < 4; ++k)
            out[isa::kPatchTessOuterSlot + k] = std::bit_cast<uint32_t>(default_outer_[k]);
        for (uint32_t k = 0; k < 2; ++k)
            out[isa::kPatchTessInnerSlot + k] = std::bit_cast<uint32_t>(default_inner_[k]);
    }
}

DrawRun::TessWork DrawRun::tessellate(size_t pi) {
    Counters& c = rec_.counters;
    const std::vector<uint32_t>& out = patch_out_.at(pi);
    if (out.empty()) fail("internal error: patch {} tessellated before its control stage ran", pi);
    TessParams tp = tess_;
    for (int k = 0; k < 4; ++k)
        tp.outer[k] = std::bit_cast<float>(out[isa::kPatchTessOuterSlot + uint32_t(k)]);
    for (int k = 0; k < 2; ++k)
        tp.inner[k] = std::bit_cast<float>(out[isa::kPatchTessInnerSlot + uint32_t(k)]);
    const TessOutput t = func::tessellate(tp);
    TessWork r;
    ++c.ts_patches;
    if (t.discarded) {
        ++c.ts_discarded;
        r.discarded = true;
        return r;
    }
    const uint32_t W = g_.cfg_.warp_width;
    std::vector<uint32_t> ids(t.coords.size());
    for (size_t k = 0; k < t.coords.size(); ++k) {
        ids[k] = gs_ ? tes_count_++ : vstore_.add();
        // Clipping adds vertices to the store too (the timing model clips
        // while patches are still being tessellated), so ids have gaps.
        if (domain_coord_.size() <= ids[k]) domain_coord_.resize(size_t(ids[k]) + 1);
        domain_coord_[ids[k]] = t.coords[k];
        open_domain_.lanes.emplace_back(uint32_t(pi), ids[k]);
        open_domain_.max_id = ids[k];
        if (open_domain_.lanes.size() == W) {
            domain_batches_.push_back(std::move(open_domain_));
            open_domain_ = VertexBatch{};
            ++r.batches_closed;
        }
    }
    const uint32_t per = t.prim == TessOutput::Prim::Points  ? 1
                         : t.prim == TessOutput::Prim::Lines ? 2
                                                             : 3;
    for (size_t k = 0; k + per <= t.indices.size(); k += per) {
        if (gs_) {
            // Into the geometry shader, numbered in the order made.
            GeomPrim g{};
            for (uint32_t j = 0; j < per; ++j) g.v[j] = ids[t.indices[k + j]];
            g.primitive_id = uint32_t(geom_in_.size());
            geom_in_.push_back(g);
            continue;
        }
        Primitive p{};
        p.count = uint8_t(per);
        for (uint32_t j = 0; j < per; ++j) p.v[j] = ids[t.indices[k + j]];
        p.provoking = p.v[per - 1];
        p.id = patches_[pi].primitive_id;  // the patch's gl_PrimitiveID
        if (!discard_all_) prims_in_.push_back(p);
    }
    if (gs_) geom_prims_.resize(num_geometry_warps());
    r.points = uint32_t(t.coords.size());
    r.primitives = uint32_t(t.primitives());
    c.ts_domain_points += r.points;
    c.ts_primitives += r.primitives;
    return r;
}

bool DrawRun::close_domain_batch() {
    if (open_domain_.lanes.empty()) return false;
    domain_batches_.push_back(std::move(open_domain_));
    open_domain_ = VertexBatch{};
    return true;
}

void DrawRun::shade_evaluation(size_t bi, isa::WarpTrace* trace) {
    const VertexBatch& batch = domain_batches_.at(bi);
    const isa::Program& tes = *tes_;
    const uint32_t W = g_.cfg_.warp_width;
    Counters& c = rec_.counters;
    isa::Warp& w = ewarp_;
    begin_warp(w, batch.lanes.size(), false, trace, tex_);
    w.patch_in.fill(nullptr);
    w.patch_out.fill(nullptr);
    for (size_t l = 0; l < batch.lanes.size(); ++l)
        w.patch_in[l] = patch_out_.at(batch.lanes[l].first).data();
    for (const auto& in : tes.inputs) {
        for (size_t l = 0; l < batch.lanes.size(); ++l) {
            const auto [patch, id] = batch.lanes[l];
            switch (in.builtin) {
                case isa::Builtin::TessCoord: {
                    const TessCoord& tc = domain_coord_.at(id);
                    const float uvw[3] = {tc.u, tc.v, tc.w};
                    for (size_t k = 0; k < in.regs.size() && k < 3; ++k)
                        w.reg(in.regs[k])[l] = std::bit_cast<uint32_t>(uvw[k]);
                    break;
                }
                case isa::Builtin::PrimitiveId:
                    w.reg(in.regs.at(0))[l] = patches_[patch].primitive_id;
                    break;
                case isa::Builtin::PatchVertices:
                    // The control shader's output patch, or the input patch.
                    w.reg(in.regs.at(0))[l] = tcs_ ? tcs_->tess_output_vertices : patch_vertices_;
                    break;
                default:
                    fail("{}: input {} is not available to a tessellation evaluation shader",
                         tes.name, in.name);
            }
        }
    }
    for (const auto& out : tes.outputs)
        for (uint16_t r : out.regs) std::fill_n(w.reg(r), W, 0u);
    isa::run(tes, w);
    w.trace = nullptr;
    tex_.set_trace(nullptr);
    ++c.tes_warps;
    c.tes_invocations += batch.lanes.size();
    c.tes_instructions += w.stats.warp_instructions.total();
    if (gs_)
        store_rows(tes, w, batch.lanes, tes_rows_);
    else
        store_outputs(tes, w, batch.lanes);
}

}  // namespace gpusim::func
