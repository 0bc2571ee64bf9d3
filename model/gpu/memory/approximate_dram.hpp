#pragma once

// The approximate DRAM backend: dram::Approximate prices each burst as it
// is asked (latency by row outcome, data-bus reservations, batched write
// drains and refresh; no scheduling), so every request is answered at once.

#include "dram/dram.hpp"
#include "gpu/memory/dram_backend.hpp"

namespace gpusim::gpu {

class ApproximateDram final : public DramBackend {
  public:
    explicit ApproximateDram(const dram::Params& p) : p_(p), model_(p) {}
    uint64_t access(uint64_t address, uint32_t bursts, bool write, uint64_t arrival, MemSink*,
                    uint64_t) override {
        uint64_t done = arrival;
        for (uint32_t b = 0; b < bursts; ++b)
            done = std::max(
                done, model_.access(address + uint64_t(b) * p_.org.burst_bytes(), write, arrival));
        if (!write) read_bursts_ += bursts;
        return done;
    }
    void add_counts(DramCounts& c) const override;
    size_t queued(uint32_t) const override { return 0; }

  private:
    dram::Params p_;
    dram::Approximate model_;
    uint64_t read_bursts_ = 0;
};

}  // namespace gpusim::gpu
