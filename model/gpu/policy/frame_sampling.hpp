#pragma once

// Frame sampling, after MEGsim: a cheap pass through the driver measures
// each frame, k-means groups frames with like measures (clustering.hpp), and
// the frame nearest each cluster's centre is simulated for all of them.
// The frame before each representative is simulated too, so that the
// representative starts with the caches and open rows it would have had
// (frames run functionally leave no trace in the timing model's state); its
// figures are still its representative's. Draws of simulated frames go to
// the level policy it wraps.

#include <memory>

#include "gpu/policy/draw_policy.hpp"

namespace gpusim::gpu {

class FrameSampling final : public DrawPolicy {
  public:
    // `representative`: per frame, the frame simulated for it (itself when simulated).
    FrameSampling(std::vector<int64_t> representative, std::unique_ptr<DrawPolicy> level)
        : rep_(std::move(representative)), level_(std::move(level)) {}
    FrameRole frame(uint32_t f) const override { return role(rep_, f); }
    // Frame f's role under the choice `representative` (per frame, the frame
    // simulated for it): simulated, the warm-up before a representative, or skipped.
    static FrameRole role(const std::vector<int64_t>& representative, uint32_t f);
    int64_t representative(uint32_t f) const override {
        return f < rep_.size() ? rep_[f] : int64_t(f);
    }
    DrawChoice choose(const DrawInfo& d) override { return level_->choose(d); }
    Interval estimate(const DrawInfo& d, const func::DrawRecord& r) override {
        return level_->estimate(d, r);
    }
    void observe(const DrawInfo& d, const func::DrawRecord& r, const Interval& iv,
                 DramModel ran) override {
        level_->observe(d, r, iv, ran);
    }
    DramModel between_draws() const override { return level_->between_draws(); }
    const std::vector<AdaptiveChoice>* adaptive_choices() const override {
        return level_->adaptive_choices();
    }

  private:
    std::vector<int64_t> rep_;
    std::unique_ptr<DrawPolicy> level_;
};

}  // namespace gpusim::gpu
