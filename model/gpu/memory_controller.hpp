#pragma once

// The memory controller and DRAM in the timing model. Lines from the L2
// are split into bursts and mapped to channels. At the detailed fidelity
// each channel runs dram::Controller (FR-FCFS, bank timing, refresh) in the
// memory clock; at the approximate fidelity dram::Approximate prices each
// burst (latency by row outcome, data-bus reservations, no scheduling).

#include <queue>

#include "dram/dram.hpp"
#include "gpu/sim.hpp"

namespace gpusim::gpu {

class MemoryController : public sc_core::sc_module, public MemTarget {
  public:
    MemoryController(sc_core::sc_module_name name, Context& ctx, const dram::Params& p,
                     bool detailed, uint32_t line_bytes);

    Tick request(const MemRequest& r, Tick at) override;
    // Switches between the detailed and the approximate DRAM (at a draw
    // boundary; requests already queued finish where they are).
    void set_detailed(bool d) { detailed_ = d; }
    bool detailed() const { return detailed_; }
    const dram::Params& params() const { return p_; }
    // Copies the controllers' counts into the statistics.
    void sync_stats();
    // Bursts queued for channel c, in the controller and waiting for room.
    size_t queued(uint32_t c) const;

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
    bool detailed_;
    uint32_t line_bytes_, bursts_per_line_;
    std::vector<dram::Controller> ctl_;
    dram::Approximate approx_;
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
    std::vector<dram::Completion> done_;
    sc_core::sc_event wake_;
    Tick wake_at_ = kNeverTick;

    std::vector<Block*> channel_blocks_;
    std::vector<uint64_t*> channel_bytes_;
    std::array<uint64_t*, kClients> read_bytes_{}, write_bytes_{};
    uint64_t *row_hits_, *row_misses_, *row_conflicts_, *acts_, *refreshes_, *reads_, *writes_,
        *forwarded_;
    uint64_t *latency_sum_, *latency_count_, *queue_full_;
    std::array<uint64_t*, 4> tex_mode_bytes_{};  // texture reads by filter mode
};

}  // namespace gpusim::gpu
