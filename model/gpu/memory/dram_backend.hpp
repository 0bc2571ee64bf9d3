#pragma once

// What prices the memory controller's requests: the detailed DRAM
// (detailed_dram.hpp: dram::Controller per channel, FR-FCFS, bank timing and
// refresh, stepped in the memory clock) or the approximate one
// (approximate_dram.hpp: dram::Approximate's latency by row outcome and
// data-bus reservations, answered at once). Adaptive builds both and the
// controller switches between them at draw boundaries.

#include <cstdint>
#include <vector>

#include "gpu/common/sim.hpp"

namespace gpusim::gpu {

// Counts a backend kept itself, copied into the controller's statistics
// before each snapshot (both backends' summed: a run may use both).
struct DramCounts {
    std::vector<uint64_t> channel_busy, channel_refresh_stall, channel_bytes;
    uint64_t row_hits = 0, row_misses = 0, row_conflicts = 0, acts = 0, refreshes = 0;
    uint64_t reads = 0, writes = 0, forwarded_reads = 0;
    uint64_t read_latency_sum = 0, read_latency_count = 0;
    uint64_t queue_full_cycles = 0;  // memory cycles bursts waited for room in their queue
};

class DramBackend {
  public:
    static constexpr uint64_t kPending = UINT64_MAX;
    virtual ~DramBackend() = default;
    // A line's `bursts` bursts from byte `address`, arriving at memory cycle
    // `arrival`. Returns the memory cycle the last burst's data is done when
    // the model knows it now; else kPending, and for a read the sink is called
    // back when its last burst completes.
    virtual uint64_t access(uint64_t address, uint32_t bursts, bool write, uint64_t arrival,
                            MemSink* sink, uint64_t tag) = 0;
    virtual void add_counts(DramCounts& c) const = 0;
    // Bursts queued for channel c (the timeline's gauge; 0 where nothing queues).
    virtual size_t queued(uint32_t channel) const = 0;
};

}  // namespace gpusim::gpu
