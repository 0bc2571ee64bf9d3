#pragma once

// The detailed DRAM backend: each channel runs dram::Controller (read and
// write queues, FR-FCFS, every JEDEC timing rule, write drains, refresh) in
// the memory clock. A line's bursts arrive at its arrival cycle and wait in
// arrival order for room in their channel's queues; a channel is stepped
// only at the cycle its controller's next_event() named after its last
// change.

#include <deque>
#include <queue>

#include "dram/dram.hpp"
#include "gpu/memory/dram_backend.hpp"

namespace gpusim::gpu {

class DetailedDram final : public sc_core::sc_module, public DramBackend {
  public:
    DetailedDram(sc_core::sc_module_name name, Context& ctx, const dram::Params& p);

    uint64_t access(uint64_t address, uint32_t bursts, bool write, uint64_t arrival, MemSink* sink,
                    uint64_t tag) override;
    void add_counts(DramCounts& c) const override;
    size_t queued(uint32_t c) const override { return ctl_[c].queued() + waiting_[c].size(); }

  private:
    struct Line {
        MemSink* sink = nullptr;
        uint64_t tag = 0;
        uint32_t left = 0;
        uint64_t done = 0;  // memory cycle
        bool write = false;
    };
    struct Pending {
        uint64_t arrival;  // memory cycle
        uint64_t seq;
        uint64_t address;  // of its first burst (a line's bursts arrive together, in order)
        uint32_t line;     // index into lines_
        uint32_t bursts;
        bool write;
        bool operator>(const Pending& o) const {
            return arrival != o.arrival ? arrival > o.arrival : seq > o.seq;
        }
    };
    void tick();
    void schedule(uint64_t cycle);
    void finish_burst(uint32_t line, uint64_t done_cycle);

    Context& ctx_;
    dram::Params p_;
    std::vector<dram::Controller> ctl_;
    std::vector<std::deque<Pending>> waiting_;  // arrived, queue full
    // Per channel, the next cycle its controller could issue a command, as
    // it answered after its last change (a request taken or a command issued);
    // the cycles before it are not stepped.
    std::vector<uint64_t> due_;
    std::priority_queue<Pending, std::vector<Pending>, std::greater<Pending>> pending_;
    std::vector<Line> lines_;
    std::vector<uint32_t> free_lines_;
    uint64_t seq_ = 0;
    uint64_t last_cycle_ = 0;
    uint64_t read_bursts_done_ = 0, queue_full_cycles_ = 0;
    std::vector<dram::Completion> done_;
    sc_core::sc_event wake_;
    Tick wake_at_ = kNeverTick;
};

}  // namespace gpusim::gpu
