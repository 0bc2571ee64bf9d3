#pragma once

// Draw sampling, after Intel's 3D workload subsetting: draws with the same
// draw_key (program, primitive mode and count, instances, render targets)
// form a cluster; its first draw is simulated (at the level policy it
// wraps) and the others run functionally and take its figures scaled by
// their own functional work (clustering.hpp's draw_work).

#include <memory>
#include <unordered_map>

#include "gpu/policy/draw_policy.hpp"

namespace gpusim::gpu {

class DrawSampling final : public DrawPolicy {
  public:
    explicit DrawSampling(std::unique_ptr<DrawPolicy> level) : level_(std::move(level)) {}
    DrawChoice choose(const DrawInfo& d) override;
    Interval estimate(const DrawInfo& d, const func::DrawRecord& r) override;
    void observe(const DrawInfo& d, const func::DrawRecord& r, const Interval& iv,
                 DramModel ran) override;
    DramModel between_draws() const override { return level_->between_draws(); }
    const std::vector<AdaptiveChoice>* adaptive_choices() const override {
        return level_->adaptive_choices();
    }

  private:
    struct Representative {
        size_t draw;
        double work;
        Interval figures;
    };
    std::unique_ptr<DrawPolicy> level_;
    std::unordered_map<uint64_t, Representative> reps_;
};

// The work of a draw from its functional counters, for scaling a cluster
// representative's timing to another member.
double draw_work_of(const func::DrawRecord& r);

}  // namespace gpusim::gpu
