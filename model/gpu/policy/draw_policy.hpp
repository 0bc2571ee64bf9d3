#pragma once

// How the command processor times each draw: the fidelity level and the
// sampling method, as a policy the command processor asks before each draw
// and tells after it (in the spirit of DRAMSys's scheduler and refresh
// interfaces). Implementations, each in its file:
//   FixedLevel    (this file) every draw at one DRAM model: approximate or detailed
//   Adaptive      (adaptive.hpp) approximate unless a draw's kind showed the
//                 indicators that approximate timing goes wrong
//   DrawSampling  (draw_sampling.hpp) one draw per cluster of like draws is
//                 simulated, the others estimated from it
//   FrameSampling (frame_sampling.hpp) the representatives of clusters of
//                 like frames (and the frame before each, to warm up) are
//                 simulated, the others run functionally only
// The sampling policies wrap a level policy and pass the draws they simulate
// on to it.

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "gcs/packets.hpp"
#include "gcs/registers.hpp"
#include "gpu/common/interval.hpp"
#include "gpu/protocol.hpp"

namespace gpusim::gpu {

// Draws alike enough to share a timing: program, mode, count, instances,
// index size and render targets.
uint64_t draw_key(const gcs::DrawPkt& d, const gcs::RegisterFile& regs,
                  const gcs::RenderTargetsPkt& t);

struct DrawInfo {
    uint64_t key = 0;  // draw_key()
    size_t index = 0;  // its number in the run
};

struct DrawChoice {
    bool estimate = false;  // not simulated: its figures come from estimate()
    DramModel model = DramModel::Approximate;
};

// The adaptive mode's decision for one draw, and why (report.json's "adaptive").
struct AdaptiveChoice {
    size_t draw = 0;
    bool detailed = false;
    std::string reason;
};

class DrawPolicy {
  public:
    enum class FrameRole : uint8_t {
        Simulated,  // its packets are timed
        Warmup,     // timed to warm caches and rows for the next, figures from its representative
        Skipped,    // run functionally only, figures from its representative
    };
    virtual ~DrawPolicy() = default;
    virtual FrameRole frame(uint32_t) const { return FrameRole::Simulated; }
    // The frame whose figures a warm-up or skipped frame takes.
    virtual int64_t representative(uint32_t f) const { return int64_t(f); }
    virtual DrawChoice choose(const DrawInfo& d) = 0;
    // An estimated draw's figures, once it has run functionally (`r`).
    virtual Interval estimate(const DrawInfo& d, const func::DrawRecord& r);
    // A simulated draw's measured figures, and the model it ran at.
    virtual void observe(const DrawInfo& d, const func::DrawRecord& r, const Interval& iv,
                         DramModel ran) {}
    // The DRAM model outside draws (uploads, copies, clears, command fetch).
    virtual DramModel between_draws() const = 0;
    virtual const std::vector<AdaptiveChoice>* adaptive_choices() const { return nullptr; }
};

class FixedLevel final : public DrawPolicy {
  public:
    explicit FixedLevel(DramModel m) : m_(m) {}
    DrawChoice choose(const DrawInfo&) override { return {false, m_}; }
    DramModel between_draws() const override { return m_; }

  private:
    DramModel m_;
};

}  // namespace gpusim::gpu
