// A draw's fragment warps: interpolation, shading with derivatives in quads, and the ROP's tests,
// blending and writes.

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

class FragmentInterpolator final : public isa::Interpolator {
  public:
    // Per lane: its primitive's planes (`oow`, the plane of 1/w, then two per
    // slot that the shader interpolates: linear, and perspective from the
    // values times 1/w), its pixel in the setup space, and 1/oow there.
    const Plane* planes[isa::kMaxWarpWidth];
    const float* prov[isa::kMaxWarpWidth];
    float x[isa::kMaxWarpWidth], y[isa::kMaxWarpWidth];
    float w[isa::kMaxWarpWidth];
    // The centroid's offset from the centre in window coordinates, per lane;
    // for a lane of a per-sample quad (bit l of at_sample), its sample's.
    float cx[isa::kMaxWarpWidth], cy[isa::kMaxWarpWidth];
    uint64_t at_sample = 0;
    const int32_t* slot_index = nullptr;  // slot -> its plane pair's index
    float y_sign = 1;                     // -1 when the setup space is y-down
    uint32_t samples = 1;

    // Lane l's value at the centre + (ox, oy) pixels; an offset of zero
    // gives the centre's bits.
    float at(uint32_t slot, uint8_t mode, uint32_t l, float ox, float oy) const {
        if (mode & isa::kInterpFlat) return prov[l][slot];
        const Plane* pl = planes[l];
        const float px = x[l] + ox, py = y[l] + y_sign * oy;
        const Plane* p = pl + 1 + 2 * slot_index[slot];
        if (mode & isa::kInterpLinear) return p[0].at(px, py);
        const float rw = (ox == 0 && oy == 0) ? w[l] : 1.0f / pl[0].at(px, py);
        return p[1].at(px, py) * rw;
    }
    void interpolate_at_offset(uint32_t slot, uint8_t mode, uint64_t mask, const float* dx,
                               const float* dy, float* out) override {
        for (uint32_t l = 0; mask; ++l, mask >>= 1)
            if (mask & 1) out[l] = at(slot, mode, l, dx[l], dy[l]);
    }
    // GLSL 4.60 §8.13.2: "If multisample buffers are not available, the input
    // variable will be evaluated at the center of the pixel"; an index
    // outside the pixel's samples gives undefined values (the centre here).
    void interpolate_at_sample(uint32_t slot, uint8_t mode, uint64_t mask, const uint32_t* sample,
                               float* out) override {
        for (uint32_t l = 0; mask; ++l, mask >>= 1) {
            if (!(mask & 1)) continue;
            float ox = 0, oy = 0;
            if (samples > 1 && sample[l] < samples) {
                const auto pos = gcs::sample_position(samples, sample[l]);
                ox = float(pos[0]) / 16.0f - 0.5f;
                oy = float(pos[1]) / 16.0f - 0.5f;
            }
            out[l] = at(slot, mode, l, ox, oy);
        }
    }

    // GL 4.6 §14.3.1.1: a per-sample invocation reads every input at its
    // sample (centroid or not).
    void interpolate(uint32_t slot, uint8_t mode, uint64_t mask, float* out) override {
        const bool centroid = (mode & isa::kInterpCentroid) != 0;
        for (uint32_t l = 0; mask; ++l, mask >>= 1)
            if (mask & 1)
                out[l] = centroid || (at_sample >> l & 1) ? at(slot, mode, l, cx[l], cy[l])
                                                          : at(slot, mode, l, 0, 0);
    }
};

}  // namespace

void DrawRun::shade_fragments(FragmentWarp& fw, isa::WarpTrace* trace, uint32_t worker) {
    const isa::Program& fs = *fs_;
    const uint32_t W = g_.cfg_.warp_width;
    ShadeContext& ctx = *contexts_.at(worker);
    Counters& c = *ctx.counters;
    isa::Warp& w = ctx.fwarp;
    const isa::IoVar* frag_coord = fs.input(isa::Builtin::FragCoord);
    const isa::IoVar* front_facing = fs.input(isa::Builtin::FrontFacing);
    const isa::IoVar* point_coord = fs.input(isa::Builtin::PointCoord);
    const isa::IoVar* helper = fs.input(isa::Builtin::HelperInvocation);
    const isa::IoVar* primitive_id = fs.input(isa::Builtin::PrimitiveId);
    const isa::IoVar* sample_mask_in = fs.input(isa::Builtin::SampleMaskIn);
    const isa::IoVar* sample_id = fs.input(isa::Builtin::SampleId);
    const isa::IoVar* sample_position = fs.input(isa::Builtin::SamplePosition);
    const isa::IoVar* depth_out = fs.output(isa::Builtin::FragDepth);
    const isa::IoVar* sample_mask_out = fs.output(isa::Builtin::SampleMask);
    // Each colour target's channels: the register that holds it, or none
    // (0, alpha 1). Outputs with component qualifiers share a location
    // (GLSL 4.60 §4.4.2); an output array (out vec4 c[3]) has its elements
    // in consecutive registers.
    constexpr uint32_t kNoReg = UINT32_MAX;
    std::array<std::array<uint32_t, 4>, kMaxColorTargets> target_reg;
    for (auto& t : target_reg) t.fill(kNoReg);
    std::array<bool, kMaxColorTargets> target_written{};
    for (const auto& o : fs.outputs)
        if (o.builtin == isa::Builtin::None)
            for (uint32_t k = 0; k < o.locations; ++k) {
                if (o.location + k >= kMaxColorTargets) continue;
                target_written[o.location + k] = true;
                for (uint32_t ch = 0; ch < o.components && o.component + ch < 4; ++ch)
                    target_reg[o.location + k][o.component + ch] = o.regs[k * o.components + ch];
            }
    // Written channel by channel into its place: a colour built in a local
    // and copied whole stalled on store forwarding (4-byte stores, a 16-byte
    // load), a third of this function's time at 1080p.
    auto target_colour = [&](uint32_t t, uint32_t lane, RGBA& col) {
        for (uint32_t ch = 0; ch < 4; ++ch)
            col[ch] = target_reg[t][ch] != kNoReg
                          ? std::bit_cast<float>(w.reg(target_reg[t][ch])[lane])
                          : (ch == 3 ? 1.0f : 0.0f);
    };

    FragmentInterpolator interp;
    interp.samples = samples_;
    interp.slot_index = slot_index_.data();
    const int32_t flip = raster_.flip_height();
    interp.y_sign = flip ? -1.0f : 1.0f;
    w.interp = &interp;
    interp.at_sample = 0;
    const size_t n = fw.quads.size();
    begin_warp(w, n * 4, true, trace, *ctx.tex);
    if (!fw.prims.captured) capture_primitives(fw);
    const FragmentWarp::Primitives& prims = fw.prims;
    const size_t per_prim = 1 + 2 * ipa_slots_.size();
    const size_t slots = vstore_.slots();
    for (size_t k = 0; k < n; ++k) {
        const Quad& q = fw.quads[k];
        const uint32_t pi = prims.of_quad[k];
        const FragmentWarp::Primitives::Info& p = prims.info[pi];
        const Plane* pl = prims.planes.data() + pi * per_prim;
        for (uint32_t px = 0; px < 4; ++px) {
            const uint32_t l = uint32_t(k) * 4 + px;
            if (!(q.cover & (1u << px))) w.helpers |= 1ull << l;
            interp.planes[l] = pl;
            interp.prov[l] = prims.provoking.data() + pi * slots;
            const int32_t ix = q.x + int32_t(px & 1), iy = q.y + int32_t(px >> 1);
            interp.x[l] = float(ix);
            interp.y[l] = float(flip ? flip - 1 - iy : iy);
            const float oow = pl[0].at(interp.x[l], interp.y[l]);
            interp.w[l] = 1.0f / oow;
            // Centroid (ES 3.2 §14.3.1.1): a location inside the pixel and the
            // primitive; the centre, unless a multisample pixel is partly
            // covered: then its first covered sample.
            const uint32_t full = (1u << samples_) - 1;
            interp.cx[l] = interp.cy[l] = 0;
            // A per-sample quad's lanes are at its sample, every pixel's the same one.
            const bool at_sample = q.sample != Quad::kEverySample;
            if (at_sample || (samples_ > 1 && q.smask[px] && q.smask[px] != full)) {
                const auto pos = gcs::sample_position(
                    samples_, at_sample ? q.sample : uint32_t(std::countr_zero(q.smask[px])));
                interp.cx[l] = float(pos[0]) / 16.0f - 0.5f;
                interp.cy[l] = float(pos[1]) / 16.0f - 0.5f;
                if (at_sample) interp.at_sample |= 1ull << l;
            }
            float fx = float(ix) + 0.5f, fy = float(iy) + 0.5f;
            if (frag_coord) {
                // At the sample for a per-sample invocation, as llvmpipe
                // interpolates the position (GLSL 4.60 §7.1.2: "one of the
                // fragment samples").
                float z = q.z[px], fw_ = oow;
                if (at_sample) {
                    fx += interp.cx[l];
                    fy += interp.cy[l];
                    // The slopes of the captured primitive (the draw's
                    // list may grow meanwhile on another thread).
                    z = depth_at(q, px, p.dzdx, p.dzdy, interp.cx[l], interp.cy[l]);
                    fw_ = pl[0].at(interp.x[l] + interp.cx[l],
                                   interp.y[l] + interp.y_sign * interp.cy[l]);
                }
                w.freg(frag_coord->regs[0])[l] = fx;
                w.freg(frag_coord->regs[1])[l] = fy;
                w.freg(frag_coord->regs[2])[l] = z;
                w.freg(frag_coord->regs[3])[l] = fw_;
            }
            // GLSL 4.60 §7.1.5: gl_SampleID is the sample being shaded (0
            // when not shading per sample), gl_SamplePosition its place in
            // the pixel, (0.5, 0.5) on a single-sample target.
            if (sample_id) w.reg(sample_id->regs[0])[l] = at_sample ? q.sample : 0u;
            if (sample_position && sample_position->regs.size() >= 2) {
                w.freg(sample_position->regs[0])[l] = 0.5f + interp.cx[l] * float(at_sample);
                w.freg(sample_position->regs[1])[l] = 0.5f + interp.cy[l] * float(at_sample);
            }
            if (front_facing) w.reg(front_facing->regs[0])[l] = p.front ? ~0u : 0u;
            if (helper) w.reg(helper->regs[0])[l] = (q.cover & (1u << px)) ? 0u : ~0u;
            if (primitive_id) w.reg(primitive_id->regs[0])[l] = p.primitive_id;
            // GLSL 4.60 §7.1.5: "the set of samples covered by the primitive
            // generating the fragment" (bit 0 for a covered single-sampled
            // pixel; none for a helper).
            if (sample_mask_in) w.reg(sample_mask_in->regs[0])[l] = q.smask[px];
            if (point_coord && point_coord->regs.size() >= 2) {
                // ES 3.2 §14.4: s = 1/2 + (x_f + 1/2 - x_w) / size, t = 1/2 - (y_f + 1/2 - y_w) /
                // size.
                w.freg(point_coord->regs[0])[l] = p.is_point ? 0.5f + (fx - p.px) / p.psize : 0.0f;
                w.freg(point_coord->regs[1])[l] = p.is_point ? 0.5f - (fy - p.py) / p.psize : 0.0f;
            }
        }
    }
    for (const auto& o : fs.outputs)
        for (uint16_t reg : o.regs) std::fill_n(w.reg(reg), W, 0u);
    isa::run(fs, w);
    w.trace = nullptr;
    ctx.tex->set_trace(nullptr);
    ++c.ps_warps;
    g_.account_shader(w.stats, false, c);
    fw.color.assign(n, {});
    fw.depth.assign(n, {});
    for (uint32_t t = 1; t < kMaxColorTargets; ++t) {
        auto& mc = fw.more_color[t - 1];
        mc.clear();
        if (!target_written[t] || !rop_.has_target(t)) continue;
        mc.assign(n, {});
        for (size_t k = 0; k < n; ++k)
            for (uint32_t px = 0; px < 4; ++px) target_colour(t, uint32_t(k) * 4 + px, mc[k][px]);
    }
    fw.killed = w.killed;
    // gl_SampleMask (GLSL 4.60 §7.1.5): the samples each invocation may
    // write, on a multisample target (GL 4.6 §17.3.3).
    fw.sample_mask.clear();
    if (sample_mask_out && samples_ > 1)
        for (uint32_t l = 0; l < n * 4; ++l)
            fw.sample_mask.push_back(w.reg(sample_mask_out->regs[0])[l]);
    for (size_t k = 0; k < n; ++k) {
        for (uint32_t px = 0; px < 4; ++px) {
            const uint32_t l = uint32_t(k) * 4 + px;
            RGBA& col = fw.color[k][px];
            if (target_written[0])
                target_colour(0, l, col);
            else
                col = RGBA{0, 0, 0, 1};
            // Covered pixels only (helpers' results are unused).
            if ((fw.quads[k].cover >> px & 1) && (std::isnan(col[0]) || std::isnan(col[1]) ||
                                                  std::isnan(col[2]) || std::isnan(col[3])))
                ++c.ps_nan_colors;
            fw.depth[k][px] =
                depth_out
                    ? std::clamp(std::bit_cast<float>(w.reg(depth_out->regs[0])[l]), 0.0f, 1.0f)
                    : fw.quads[k].z[px];
        }
    }
    fw.shaded = true;
}

void DrawRun::capture_primitives(FragmentWarp& fw) const {
    FragmentWarp::Primitives& out = fw.prims;
    const VertexStore& store = vstore_;
    const size_t slots = store.slots();
    out.info.clear();
    out.planes.clear();
    out.provoking.clear();
    out.of_quad.clear();
    // Each primitive's planes, made once per warp (a warp's quads mostly
    // share one).
    uint32_t last_prim = UINT32_MAX;
    for (const Quad& q : fw.quads) {
        if (q.prim != last_prim) {
            last_prim = q.prim;
            const RasterPrim& p = prims_[q.prim];
            out.info.push_back({p.front, p.is_point, p.primitive_id, p.px, p.py, p.psize, p.dzdx,
                                p.dzdy, p.layer});
            const PlaneSetup& s = p.setup;
            out.planes.push_back(make_plane(s, s.inv_w[0], s.inv_w[1], s.inv_w[2]));
            const float* a[3] = {store.attr(s.id[0]), store.attr(s.id[1]), store.attr(s.id[2])};
            for (const uint32_t slot : ipa_slots_) {
                const float v0 = a[0][slot], v1 = a[1][slot], v2 = a[2][slot];
                out.planes.push_back(make_plane(s, v0, v1, v2));
                // lp_state_setup.c's apply_perspective_corr: the values times 1/w.
                out.planes.push_back(
                    make_plane(s, v0 * s.inv_w[0], v1 * s.inv_w[1], v2 * s.inv_w[2]));
            }
            const float* prov = store.attr(p.provoking);
            out.provoking.insert(out.provoking.end(), prov, prov + slots);
        }
        out.of_quad.push_back(uint32_t(out.info.size() - 1));
    }
    out.captured = true;
}

void DrawRun::rop(const FragmentWarp& fw) {
    rop_pixels_.clear();
    rop_on(fw, rop_, rec_.counters, 0, 1, &rop_pixels_, false);
}

std::unique_ptr<Rop> DrawRun::colour_rop() const {
    auto r = std::make_unique<Rop>(rop_);
    r->reset_counters();
    // Its colour writes leave the hierarchical Z alone, and so must it (the
    // rasterizer's early tests use that map meanwhile).
    r->detach_hiz();
    return r;
}

void DrawRun::prepare_rop_ahead() {
    if (!ahead_rop_) ahead_rop_ = colour_rop();
}

void DrawRun::rop_ahead(const FragmentWarp& fw, std::vector<std::array<int32_t, 4>>& pixels) {
    pixels.clear();
    rop_on(fw, *ahead_rop_, ahead_counters_, 0, 1, &pixels, true);
}

void DrawRun::prepare_rop_parts(uint32_t parts) {
    part_counters_.resize(std::max<size_t>(part_counters_.size(), parts));
    while (part_rops_.size() < parts) part_rops_.push_back(colour_rop());
}

void DrawRun::rop_part(const FragmentWarp& fw, uint32_t part, uint32_t parts) {
    rop_on(fw, *part_rops_.at(part), part_counters_.at(part), part, parts, nullptr, true);
}

void DrawRun::rop_tiles(const FragmentWarp& fw, uint32_t part, uint32_t parts) {
    ShadeContext& ctx = *contexts_.at(part);
    rop_on(fw, part ? *ctx.own_rop : rop_, *ctx.counters, part, parts, nullptr, false);
}

void DrawRun::rop_on(const FragmentWarp& fw, Rop& rop, Counters& c, uint32_t part, uint32_t parts,
                     std::vector<std::array<int32_t, 4>>* record, bool captured) {
    const bool has_color = [&] {
        for (const auto& o : fs_->outputs)
            if (o.builtin == isa::Builtin::None && o.location == 0) return true;
        return false;
    }();
    // Writes that read the colour first: blending, or a logical operation.
    const bool blend = rop.state().blend || rop.state().logic_op;
    for (size_t k = 0; k < fw.quads.size(); ++k) {
        const Quad& q = fw.quads[k];
        // A quad at even coordinates has its pixels' samples in one 8x8
        // tile of slots (a pixel's grid is at most 4 x 2 slots, so the
        // quad's is at most 8 x 4, at a multiple of its size): one part's.
        bool each_pixel = parts > 1;
        if (each_pixel && !((q.x | q.y) & 1)) {
            const auto [tx, ty] = grid_.slot(q.x, q.y, 0);
            if (uint32_t((tx >> 3) + (ty >> 3)) % parts != part) continue;
            each_pixel = false;
        }
        const uint32_t layer =
            captured ? fw.prims.info[fw.prims.of_quad[k]].layer : prims_[q.prim].layer;
        rop.select_layer(layer);
        // The timing model's record: the blend flag in bit 0, the layer above.
        const int32_t blend_layer = int32_t(layer << 1 | (blend ? 1u : 0u));
        for (uint32_t px = 0; px < 4; ++px) {
            const uint32_t l = uint32_t(k) * 4 + px;
            const int32_t x = q.x + int32_t(px & 1), y = q.y + int32_t(px >> 1);
            if (each_pixel) {
                // The pixel's samples share one 8x8 tile of slots.
                const auto [tx, ty] = grid_.slot(x, y, 0);
                if (uint32_t((tx >> 3) + (ty >> 3)) % parts != part) continue;
            }
            if (!(q.cover & (1u << px))) {
                ++c.ps_helpers;
                continue;
            }
            ++c.ps_invocations;
            if ((fw.killed >> l) & 1) {
                ++c.ps_discards;
                continue;
            }
            // Each covered sample (the pixel itself when single-sampled):
            // its own depth and stencil test, then the shaded colour.
            const uint32_t written = fw.sample_mask.empty() ? ~0u : fw.sample_mask[l];
            for (uint32_t s = 0; s < samples_; ++s) {
                if (!(q.smask[px] >> s & 1) || !(written >> s & 1)) continue;
                const auto [sx, sy] = grid_.slot(x, y, s);
                if (!early_z_ && tests_) {
                    ++c.late_z_tests;
                    const float z =
                        samples_ == 1 || fs_->writes_depth ? fw.depth[k][px] : sample_z(q, px, s);
                    if (!rop.depth_stencil(sx, sy, z, prims_[q.prim].front)) continue;
                }
                ++c.samples_passed;  // what an occlusion query counts (GL 4.6 §17.3.5)
                // The ROP's timing charges the colour writes that happen: none
                // into a missing target or through an all-false colour mask
                // (a depth-only pass).
                if (has_color && rop.write_color(sx, sy, fw.color[k][px]) && record)
                    record->push_back({sx, sy, blend_layer, 0});
                for (uint32_t t = 1; t < kMaxColorTargets; ++t) {
                    if (fw.more_color[t - 1].empty()) continue;
                    if (rop.write_color(sx, sy, fw.more_color[t - 1][k][px], t) && record)
                        record->push_back({sx, sy, blend_layer, int32_t(t)});
                }
            }
        }
    }
}

float DrawRun::sample_z(const Quad& q, uint32_t p, uint32_t s) const {
    const RasterPrim& rp = prims_[q.prim];
    const auto pos = gcs::sample_position(samples_, s);
    const float ox = float(pos[0]) / 16.0f - 0.5f, oy = float(pos[1]) / 16.0f - 0.5f;
    return depth_at(q, p, rp.dzdx, rp.dzdy, ox, oy);
}

}  // namespace gpusim::func
