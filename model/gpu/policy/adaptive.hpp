#pragma once

// Adaptive: each draw runs at the approximate DRAM model unless the last
// draw of its kind (draw_key) showed an indicator that approximate timing
// goes wrong: DRAM buses near their peak or the L2 out of MSHRs, or, when it
// ran detailed, many row conflicts or loaded read latency well over an
// unloaded row miss. The first draw of each kind runs detailed to learn its
// indicators; a kind found hot stays detailed. Outside draws (uploads,
// copies, clears, command fetch) it runs detailed: those streams are few
// and heavy, and the approximate DRAM neither reorders them nor holds their
// banks.

#include <unordered_map>

#include "dram/dram.hpp"
#include "gpu/cache/cache_module.hpp"
#include "gpu/memory/memory_controller.hpp"
#include "gpu/policy/draw_policy.hpp"
#include "gpu/policy/params.hpp"

namespace gpusim::gpu {

class Adaptive final : public DrawPolicy {
  public:
    // `dram` and `l2`: the statistics its indicators read.
    Adaptive(const AdaptiveParams& p, const Context& ctx, const dram::Params& dp,
             const DramStats& dram, const CacheStats& l2)
        : p_(p), ctx_(ctx), dp_(dp), dram_(dram), l2_(l2) {}
    DrawChoice choose(const DrawInfo& d) override;
    void observe(const DrawInfo& d, const func::DrawRecord& r, const Interval& iv,
                 DramModel ran) override;
    DramModel between_draws() const override { return DramModel::Detailed; }
    const std::vector<AdaptiveChoice>* adaptive_choices() const override { return &choices_; }

  private:
    struct Kind {
        bool detailed = false;  // next time
        std::string why;
    };
    AdaptiveParams p_;
    const Context& ctx_;
    dram::Params dp_;
    const DramStats& dram_;
    const CacheStats& l2_;
    std::unordered_map<uint64_t, Kind> kinds_;
    std::string why_;  // of the draw being simulated
    std::vector<AdaptiveChoice> choices_;
};

}  // namespace gpusim::gpu
