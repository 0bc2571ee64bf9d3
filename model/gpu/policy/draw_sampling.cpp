#include "gpu/policy/draw_sampling.hpp"

#include "gpu/policy/clustering.hpp"

namespace gpusim::gpu {

double draw_work_of(const func::DrawRecord& r) {
    const func::Counters& c = r.counters;
    return draw_work(c.vs_lane_instructions, c.ps_lane_instructions,
                     c.tex_nearest_texels + c.tex_bilinear_texels + c.tex_trilinear_texels +
                         c.tex_anisotropic_texels,
                     c.pixels_written, c.rs_quads);
}

DrawChoice DrawSampling::choose(const DrawInfo& d) {
    if (reps_.count(d.key)) return {true, DramModel::Approximate};
    return level_->choose(d);
}

Interval DrawSampling::estimate(const DrawInfo& d, const func::DrawRecord& r) {
    const Representative& rep = reps_.at(d.key);
    Interval iv = scaled(rep.figures, draw_work_of(r) / rep.work);
    iv.level = Level::Estimated;
    iv.from = int64_t(rep.draw);
    return iv;
}

void DrawSampling::observe(const DrawInfo& d, const func::DrawRecord& r, const Interval& iv,
                           DramModel ran) {
    level_->observe(d, r, iv, ran);
    reps_[d.key] = {d.index, draw_work_of(r), iv};
}

}  // namespace gpusim::gpu
