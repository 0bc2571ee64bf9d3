#include "gpu/cp/host.hpp"

#include "common/error.hpp"

namespace gpusim::gpu {

namespace {
constexpr uint64_t kSlotBytes = 64ull << 20;    // a command buffer's space in GPU memory
constexpr uint64_t kSubmitBytes = 1ull << 20;   // the host submits when a buffer has this much
constexpr uint64_t kThreadStack = 64ull << 20;  // the driver and the shader compiler recurse deeply
}  // namespace

Host::Host(sc_core::sc_module_name n, Context& ctx, func::GpuMemory& mem)
    : sc_module(n), out("out"), ctx_(ctx), mem_(mem) {
    SC_HAS_PROCESS(Host);
    SC_THREAD(run);
    set_stack_size(kThreadStack);
}

void Host::packet(gcs::Packet&& p) {
    if (auto* snap = std::get_if<gcs::SnapshotPkt>(&p)) {
        // Not in the command buffer: it costs the GPU nothing (gcs/packets.hpp).
        snapshots_.emplace_back(buf_.size(), *snap);
        return;
    }
    const size_t before = buf_.size();
    gcs::encode_into(p, buf_);
    if (buf_.size() > kSlotBytes)
        fail("a packet of {} bytes does not fit a {}-MiB command buffer", buf_.size() - before,
             kSlotBytes >> 20);
    if (std::holds_alternative<gcs::PresentPkt>(p) || buf_.size() >= kSubmitBytes) submit();
}

void Host::submit() {
    if (buf_.empty() && snapshots_.empty()) return;
    const uint64_t addr = func::GpuMemory::kCommandBase + (slot_++ % kRingSlots) * kSlotBytes;
    mem_.write(addr, buf_.data(), buf_.size());
    out->write({addr, buf_.size(), false, std::move(snapshots_)});
    buf_.clear();
    snapshots_.clear();
}

void Host::run() {
    ctx_.guard([&] {
        produce(*this);
        submit();
        out->write({0, 0, true, {}});
    });
}

}  // namespace gpusim::gpu
