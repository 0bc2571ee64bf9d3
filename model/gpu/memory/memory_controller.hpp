#pragma once

// The memory controller in the timing model: lines from the L2 are split
// into bursts and priced by a DRAM backend (memory/dram_backend.hpp), the
// detailed or the approximate one as DramSelect says (adaptive switches at
// draw boundaries; a level that cannot switch builds one backend only).
// Counts bytes per client and per filter mode here; the backends' own
// counts (row outcomes, commands, bus time) are copied into the statistics
// before each snapshot.

#include <memory>

#include "dram/dram.hpp"
#include "gpu/memory/dram_backend.hpp"
#include "gpu/protocol.hpp"

namespace gpusim::gpu {

class DetailedDram;

#define GPUSIM_DRAM_CLIENT_STATS(X)                \
    X(read_bytes, "bytes", "bytes read from DRAM") \
    X(write_bytes, "bytes", "bytes written to DRAM")
struct DramClientStats {
    GPUSIM_STATS(GPUSIM_DRAM_CLIENT_STATS)
};

#define GPUSIM_DRAM_STATS(X)                                                             \
    X(row_hits, "bursts", "column accesses to an open row")                              \
    X(row_misses, "bursts", "accesses that needed an ACT of a closed bank")              \
    X(row_conflicts, "bursts", "accesses that needed a PRE of another row, then an ACT") \
    X(activates, "commands", "ACT commands")                                             \
    X(refreshes, "commands", "all-bank refreshes (those in idle time included)")         \
    X(reads, "bursts", "read bursts")                                                    \
    X(writes, "bursts", "write bursts")                                                  \
    X(forwarded_reads, "bursts", "reads answered from the write queue")                  \
    X(read_latency_sum, "memory cycles", "sum over read bursts of arrival to last data") \
    X(read_latency_count, "bursts", "read bursts in read_latency_sum")                   \
    X(queue_full_cycles, "memory cycles",                                                \
      "cycles a burst waited because its channel's queue was full")

GPUSIM_STALLS(DramStall, Refresh)

struct DramChannelStats {
    BlockTime<DramStall> time;  // "NAME.chN": busy while its data bus transfers
    Counter bytes;              // "NAME.chN.bytes"
};

struct DramStats {
    GPUSIM_STATS(GPUSIM_DRAM_STATS)
    std::vector<DramChannelStats> channel;
    std::array<DramClientStats, kClients> client;    // "NAME.CLIENT.*"
    std::array<Counter, 4> texture_mode_read_bytes;  // "NAME.texture.MODE.read_bytes"
};

class MemoryController : public sc_core::sc_module, public MemTarget, public DramSelect {
  public:
    // `models`: the backends to build (one, or both for a run that switches).
    MemoryController(sc_core::sc_module_name name, Context& ctx, const dram::Params& p,
                     uint32_t line_bytes, bool detailed, bool approximate, DramModel first);
    ~MemoryController() override;

    Tick request(const MemRequest& r, Tick at) override;
    void select(DramModel m) override;
    DramModel selected() const override { return model_; }

    const dram::Params& params() const { return p_; }
    const DramStats& stats() const { return st_; }
    // Bursts queued for channel c, in the controller and waiting for room.
    size_t queued(uint32_t c) const { return active_->queued(c); }

  private:
    void sync();  // the backends' counts into the statistics

    Context& ctx_;
    dram::Params p_;
    uint32_t line_bytes_, bursts_per_line_;
    std::unique_ptr<DetailedDram> detailed_;
    std::unique_ptr<DramBackend> approximate_;
    DramBackend* active_ = nullptr;
    DramModel model_;
    DramStats st_;
};

}  // namespace gpusim::gpu
