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
    const float* a0[isa::kMaxWarpWidth];
    const float* a1[isa::kMaxWarpWidth];
    const float* a2[isa::kMaxWarpWidth];
    const float* prov[isa::kMaxWarpWidth];
    // [0]: at the pixel centre; [1]: at the centroid location (the same
    // unless the pixel is a partly covered multisample one).
    // The weights of vertices 1 and 2 (vertex 0's is implied: inputs
    // interpolate from it by the others' differences).
    float p1[2][isa::kMaxWarpWidth], p2[2][isa::kMaxWarpWidth];  // perspective-correct
    float l1[2][isa::kMaxWarpWidth], l2[2][isa::kMaxWarpWidth];  // screen-space
    // For interpolation elsewhere in the pixel: the screen-space barycentrics
    // b1, b2 at the centre and their slopes per pixel in x and y, the
    // vertices' 1/w, and the target's samples.
    float c1[isa::kMaxWarpWidth], c2[isa::kMaxWarpWidth];
    float d1x[isa::kMaxWarpWidth], d1y[isa::kMaxWarpWidth], d2x[isa::kMaxWarpWidth],
        d2y[isa::kMaxWarpWidth];
    const float* inv_w[isa::kMaxWarpWidth];
    uint32_t samples = 1;

    // Lane l's value at the centre + (ox, oy), by the same arithmetic as at
    // the centre (so an offset of zero gives the same bits).
    float at(uint32_t slot, uint8_t mode, uint32_t l, float ox, float oy) const {
        if (mode & isa::kInterpFlat) return prov[l][slot];
        const float b1 = c1[l] + ox * d1x[l] + oy * d1y[l];
        const float b2 = c2[l] + ox * d2x[l] + oy * d2y[l];
        const float b0 = 1.0f - b1 - b2;
        const float v0 = a0[l][slot], d1 = a1[l][slot] - v0, d2 = a2[l][slot] - v0;
        if (mode & isa::kInterpLinear) return v0 + b1 * d1 + b2 * d2;
        const float w0 = b0 * inv_w[l][0], w1 = b1 * inv_w[l][1], w2 = b2 * inv_w[l][2];
        const float s = 1.0f / (w0 + w1 + w2);
        const float q1 = w1 * s, q2 = w2 * s;
        return v0 + q1 * d1 + q2 * d2;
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

    void interpolate(uint32_t slot, uint8_t mode, uint64_t mask, float* out) override {
        const size_t at = mode & isa::kInterpCentroid ? 1 : 0;
        for (uint32_t l = 0; mask; ++l, mask >>= 1) {
            if (!(mask & 1)) continue;
            // As a plane equation from vertex 0 (a0 + b1 (a1 - a0) + b2 (a2 -
            // a0)), as llvmpipe's setup does: a value the three vertices share
            // comes out exactly, whatever the weights' rounding.
            const float v0 = a0[l][slot], d1 = a1[l][slot] - v0, d2 = a2[l][slot] - v0;
            if (mode & isa::kInterpFlat)
                out[l] = prov[l][slot];
            else if (mode & isa::kInterpLinear)
                out[l] = v0 + l1[at][l] * d1 + l2[at][l] * d2;
            else
                out[l] = v0 + p1[at][l] * d1 + p2[at][l] * d2;
        }
    }
};

}  // namespace

void DrawRun::shade_fragments(FragmentWarp& fw, isa::WarpTrace* trace) {
    const isa::Program& fs = *fs_;
    const uint32_t W = g_.cfg_.warp_width;
    Counters& c = rec_.counters;
    const isa::IoVar* frag_coord = fs.input(isa::Builtin::FragCoord);
    const isa::IoVar* front_facing = fs.input(isa::Builtin::FrontFacing);
    const isa::IoVar* point_coord = fs.input(isa::Builtin::PointCoord);
    const isa::IoVar* helper = fs.input(isa::Builtin::HelperInvocation);
    const isa::IoVar* primitive_id = fs.input(isa::Builtin::PrimitiveId);
    const isa::IoVar* depth_out = fs.output(isa::Builtin::FragDepth);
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
    auto target_colour = [&](uint32_t t, uint32_t lane) {
        RGBA col{0, 0, 0, 1};
        for (uint32_t ch = 0; ch < 4; ++ch)
            if (target_reg[t][ch] != kNoReg)
                col[ch] = std::bit_cast<float>(fwarp_.reg(target_reg[t][ch])[lane]);
        return col;
    };

    bool centroid = false;  // an input interpolated at the centroid
    for (const auto& in : fs.inputs) centroid |= (in.interp & isa::kInterpCentroid) != 0;
    centroid |= fs.interpolates_at_centroid;
    const bool off_centre = fs.interpolates_off_centre;  // IPAO / IPAS
    FragmentInterpolator interp;
    interp.samples = samples_;
    isa::Warp& w = fwarp_;
    w.interp = &interp;
    const size_t n = fw.quads.size();
    begin_warp(w, n * 4, true, trace);
    const VertexStore& store = vstore_;
    for (size_t k = 0; k < n; ++k) {
        const Quad& q = fw.quads[k];
        const RasterPrim& p = prims_[q.prim];
        for (uint32_t px = 0; px < 4; ++px) {
            const uint32_t l = uint32_t(k) * 4 + px;
            if (!(q.cover & (1u << px))) w.helpers |= 1ull << l;
            interp.a0[l] = store.attr(p.id[0]);
            interp.a1[l] = store.attr(p.id[1]);
            interp.a2[l] = store.attr(p.id[2]);
            interp.prov[l] = store.attr(p.provoking);
            if (off_centre) {
                interp.inv_w[l] = p.inv_w.data();
                interp.c1[l] = q.l1[px];
                interp.c2[l] = q.l2[px];
                interp.d1x[l] = q.l1[1] - q.l1[0];
                interp.d1y[l] = q.l1[2] - q.l1[0];
                interp.d2x[l] = q.l2[1] - q.l2[0];
                interp.d2y[l] = q.l2[2] - q.l2[0];
            }
            // Centroid (ES 3.2 §14.3.1.1): a location inside the pixel and the
            // primitive; the centre, unless a multisample pixel is partly
            // covered: then its first covered sample. The barycentrics are
            // linear in screen space, so the quad's own pixels give their slopes.
            const uint32_t full = (1u << samples_) - 1;
            float ox = 0, oy = 0;
            if (samples_ > 1 && q.smask[px] && q.smask[px] != full) {
                const auto pos =
                    gcs::sample_position(samples_, uint32_t(std::countr_zero(q.smask[px])));
                ox = float(pos[0]) / 16.0f - 0.5f;
                oy = float(pos[1]) / 16.0f - 0.5f;
            }
            float inv_sum = 0;
            for (size_t at = 0; at < (centroid ? 2u : 1u); ++at) {
                float b1 = q.l1[px], b2 = q.l2[px];
                if (at && (ox != 0 || oy != 0)) {
                    b1 += ox * (q.l1[1] - q.l1[0]) + oy * (q.l1[2] - q.l1[0]);
                    b2 += ox * (q.l2[1] - q.l2[0]) + oy * (q.l2[2] - q.l2[0]);
                }
                const float b0 = 1.0f - b1 - b2;
                interp.l1[at][l] = b1;
                interp.l2[at][l] = b2;
                const float w0 = b0 * p.inv_w[0], w1 = b1 * p.inv_w[1], w2 = b2 * p.inv_w[2];
                const float sum = w0 + w1 + w2;
                if (!at) inv_sum = sum;
                const float s = 1.0f / sum;
                interp.p1[at][l] = w1 * s;
                interp.p2[at][l] = w2 * s;
            }
            const float fx = float(q.x + int32_t(px & 1)) + 0.5f,
                        fy = float(q.y + int32_t(px >> 1)) + 0.5f;
            if (frag_coord) {
                w.freg(frag_coord->regs[0])[l] = fx;
                w.freg(frag_coord->regs[1])[l] = fy;
                w.freg(frag_coord->regs[2])[l] = q.z[px];
                w.freg(frag_coord->regs[3])[l] = inv_sum;
            }
            if (front_facing) w.reg(front_facing->regs[0])[l] = p.front ? ~0u : 0u;
            if (helper) w.reg(helper->regs[0])[l] = (q.cover & (1u << px)) ? 0u : ~0u;
            if (primitive_id) w.reg(primitive_id->regs[0])[l] = p.primitive_id;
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
    tex_.set_trace(nullptr);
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
            for (uint32_t px = 0; px < 4; ++px) mc[k][px] = target_colour(t, uint32_t(k) * 4 + px);
    }
    fw.killed = w.killed;
    for (size_t k = 0; k < n; ++k) {
        for (uint32_t px = 0; px < 4; ++px) {
            const uint32_t l = uint32_t(k) * 4 + px;
            const RGBA col = target_written[0] ? target_colour(0, l) : RGBA{0, 0, 0, 1};
            // Covered pixels only (helpers' results are unused).
            if ((fw.quads[k].cover >> px & 1) && (std::isnan(col[0]) || std::isnan(col[1]) ||
                                                  std::isnan(col[2]) || std::isnan(col[3])))
                ++c.ps_nan_colors;
            fw.color[k][px] = col;
            fw.depth[k][px] =
                depth_out
                    ? std::clamp(std::bit_cast<float>(w.reg(depth_out->regs[0])[l]), 0.0f, 1.0f)
                    : fw.quads[k].z[px];
        }
    }
    fw.shaded = true;
}

void DrawRun::rop(const FragmentWarp& fw) {
    Counters& c = rec_.counters;
    rop_pixels_.clear();
    const bool has_color = [&] {
        for (const auto& o : fs_->outputs)
            if (o.builtin == isa::Builtin::None && o.location == 0) return true;
        return false;
    }();
    const bool blend = rop_.state().blend;
    for (size_t k = 0; k < fw.quads.size(); ++k) {
        const Quad& q = fw.quads[k];
        const RasterPrim& p = prims_[q.prim];
        for (uint32_t px = 0; px < 4; ++px) {
            const uint32_t l = uint32_t(k) * 4 + px;
            if (!(q.cover & (1u << px))) {
                ++c.ps_helpers;
                continue;
            }
            ++c.ps_invocations;
            if ((fw.killed >> l) & 1) {
                ++c.ps_discards;
                continue;
            }
            const int32_t x = q.x + int32_t(px & 1), y = q.y + int32_t(px >> 1);
            // Each covered sample (the pixel itself when single-sampled):
            // its own depth and stencil test, then the shaded colour.
            for (uint32_t s = 0; s < samples_; ++s) {
                if (!(q.smask[px] >> s & 1)) continue;
                const auto [sx, sy] = grid_.slot(x, y, s);
                if (!early_z_ && tests_) {
                    ++c.late_z_tests;
                    const float z =
                        samples_ == 1 || fs_->writes_depth ? fw.depth[k][px] : sample_z(q, px, s);
                    if (!rop_.depth_stencil(sx, sy, z, p.front)) continue;
                }
                ++c.samples_passed;  // what an occlusion query counts (GL 4.6 §17.3.5)
                // The ROP's timing charges the colour writes that happen: none
                // into a missing target or through an all-false colour mask
                // (a depth-only pass).
                if (has_color && rop_.write_color(sx, sy, fw.color[k][px]))
                    rop_pixels_.push_back({sx, sy, blend ? 1 : 0, 0});
                for (uint32_t t = 1; t < kMaxColorTargets; ++t) {
                    if (fw.more_color[t - 1].empty()) continue;
                    if (rop_.write_color(sx, sy, fw.more_color[t - 1][k][px], t))
                        rop_pixels_.push_back({sx, sy, blend ? 1 : 0, int32_t(t)});
                }
            }
        }
    }
}

float DrawRun::sample_z(const Quad& q, uint32_t p, uint32_t s) const {
    const RasterPrim& rp = prims_[q.prim];
    const auto pos = gcs::sample_position(samples_, s);
    const float ox = float(pos[0]) / 16.0f - 0.5f, oy = float(pos[1]) / 16.0f - 0.5f;
    return std::clamp(q.z[p] + rp.dzdx * ox + rp.dzdy * oy, 0.0f, 1.0f);
}

}  // namespace gpusim::func
