#pragma once

// Helpers a block uses on its ports: dealing warps out to the cores'
// queues, and waiting for a batch of memory requests.

#include "gpu/protocol.hpp"

namespace gpusim::gpu {

// Round-robin dispatch of warps over a WarpPort's queues (one per core); a
// producer blocks while every queue is full.
class Distributor {
  public:
    explicit Distributor(WarpPort& cores) : cores_(cores) {}
    // Returns the cycles waited for room (back-pressure from the cores).
    uint64_t send(const WarpJob& j, const Clock& clk);

  private:
    WarpPort& cores_;
    size_t next_ = 0;
};

// Counts outstanding memory requests of one block and wakes its thread
// when they are all back.
class MemWaiter : public MemSink {
  public:
    void request(MemTarget& t, const MemRequest& r, Tick at);
    void request(MemPort& p, const MemRequest& r, Tick at) { request(*p.operator->(), r, at); }
    // Blocks until every request is back; returns when (now).
    void wait_all();
    void mem_response(uint64_t, Tick) override;

  private:
    uint32_t outstanding_ = 0;
    Tick ready_ = 0;
    sc_core::sc_event ev_;
};

}  // namespace gpusim::gpu
