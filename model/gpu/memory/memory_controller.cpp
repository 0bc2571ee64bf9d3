#include "gpu/memory/memory_controller.hpp"

#include "common/error.hpp"
#include "gpu/memory/approximate_dram.hpp"
#include "gpu/memory/detailed_dram.hpp"

namespace gpusim::gpu {

MemoryController::MemoryController(sc_core::sc_module_name name, Context& ctx,
                                   const dram::Params& p, uint32_t line_bytes, bool detailed,
                                   bool approximate, DramModel first)
    : sc_module(name), ctx_(ctx), p_(p), line_bytes_(line_bytes), model_(first) {
    const uint32_t burst = p.org.burst_bytes();
    if (line_bytes % burst && burst % line_bytes)
        fail(
            "config: the cache line ({} bytes) and the DRAM burst ({} bytes) must divide one "
            "another",
            line_bytes, burst);
    bursts_per_line_ = std::max<uint32_t>(1, line_bytes / burst);
    const std::string n = basename();
    for (uint32_t c = 0; c < p.org.channels; ++c) {
        DramChannelStats ch;
        ch.time = ctx.block<DramStall>(fmt::format("{}.ch{}", n, c), ctx.mem,
                                       "the channel's data bus was transferring", "dram");
        ch.bytes = ctx.stats.add(fmt::format("{}.ch{}.bytes", n, c), "bytes",
                                 "bytes its bursts moved (reads and writes)");
        st_.channel.push_back(ch);
    }
    for (size_t c = 0; c < kClients; ++c)
        st_.client[c].declare(ctx.stats, n + "." + gcs::client_name(Client(c)));
    for (size_t m = 0; m < 4; ++m)
        st_.texture_mode_read_bytes[m] = ctx.stats.add(
            fmt::format("{}.texture.{}.read_bytes", n, func::filter_mode_name(func::FilterMode(m))),
            "bytes", "bytes read from DRAM for texture lookups filtered this way");
    st_.declare(ctx.stats, n);
    if (detailed) detailed_ = std::make_unique<DetailedDram>("detailed", ctx, p);
    if (approximate) approximate_ = std::make_unique<ApproximateDram>(p);
    select(first);
    ctx.stats.on_snapshot([this] { sync(); });
}

MemoryController::~MemoryController() = default;

void MemoryController::select(DramModel m) {
    DramBackend* b =
        m == DramModel::Detailed ? static_cast<DramBackend*>(detailed_.get()) : approximate_.get();
    if (!b)
        throw std::logic_error(std::string("the memory controller was built without the ") +
                               (m == DramModel::Detailed ? "detailed" : "approximate") + " DRAM");
    model_ = m;
    active_ = b;
}

Tick MemoryController::request(const MemRequest& r, Tick at) {
    const Clock& mc = ctx_.mem;
    const uint64_t arrival = mc.cycle_at_or_after(at);
    DramClientStats& cs = st_.client[size_t(r.client)];
    (r.write ? cs.write_bytes : cs.read_bytes) += line_bytes_;
    if (!r.write && r.client == Client::Texture && r.sub < 4)
        st_.texture_mode_read_bytes[r.sub] += line_bytes_;
    if (!r.write)
        if (auto* fs = ctx_.texture_format(r.format)) fs->dram_bytes += line_bytes_;
    const uint64_t done =
        active_->access(r.line * line_bytes_, bursts_per_line_, r.write, arrival, r.sink, r.tag);
    if (r.write) return at;  // posted
    return done == DramBackend::kPending ? kNeverTick : mc.tick_of(done);
}

void MemoryController::sync() {
    DramCounts t;
    t.channel_busy.assign(p_.org.channels, 0);
    t.channel_refresh_stall.assign(p_.org.channels, 0);
    t.channel_bytes.assign(p_.org.channels, 0);
    if (detailed_) detailed_->add_counts(t);
    if (approximate_) approximate_->add_counts(t);
    for (uint32_t c = 0; c < p_.org.channels; ++c) {
        st_.channel[c].time.busy().set(t.channel_busy[c]);
        st_.channel[c].time.stall(DramStall::Refresh).set(t.channel_refresh_stall[c]);
        st_.channel[c].bytes.set(t.channel_bytes[c]);
    }
    st_.row_hits.set(t.row_hits);
    st_.row_misses.set(t.row_misses);
    st_.row_conflicts.set(t.row_conflicts);
    st_.activates.set(t.acts);
    st_.refreshes.set(t.refreshes);
    st_.reads.set(t.reads);
    st_.writes.set(t.writes);
    st_.forwarded_reads.set(t.forwarded_reads);
    st_.read_latency_sum.set(t.read_latency_sum);
    st_.read_latency_count.set(t.read_latency_count);
    st_.queue_full_cycles.set(t.queue_full_cycles);
}

}  // namespace gpusim::gpu
