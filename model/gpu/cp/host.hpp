#pragma once

// The host side: the driver replays the trace (`produce` runs in this
// block's thread) and its packets are written into command buffers in GPU
// memory, which are handed to the command processor, waiting when it is
// that far behind (a ring of command buffers, two in flight).

#include <functional>

#include "gcs/stream.hpp"
#include "gpu/protocol.hpp"

namespace gpusim::gpu {

class Host : public sc_core::sc_module, public gcs::PacketSink {
  public:
    static constexpr uint64_t kRingSlots = 4;
    static constexpr uint64_t kInFlight = kRingSlots - 2;  // the submission queue's depth

    Host(sc_core::sc_module_name n, Context& ctx, func::GpuMemory& mem);
    sc_core::sc_fifo_out<Submission> out;
    std::function<void(gcs::PacketSink&)> produce;

    void packet(gcs::Packet&& p) override;

  private:
    void submit();
    void run();
    Context& ctx_;
    func::GpuMemory& mem_;
    std::vector<uint8_t> buf_;
    std::vector<std::pair<uint64_t, gcs::SnapshotPkt>> snapshots_;  // beside buf_
    uint64_t slot_ = 0;
};

}  // namespace gpusim::gpu
