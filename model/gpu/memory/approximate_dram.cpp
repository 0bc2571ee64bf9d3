#include "gpu/memory/approximate_dram.hpp"

namespace gpusim::gpu {

void ApproximateDram::add_counts(DramCounts& c) const {
    const dram::Stats& s = model_.stats();
    for (uint32_t ch = 0; ch < p_.org.channels; ++ch) {
        c.channel_busy[ch] += model_.data_busy_cycles(ch);
        c.channel_refresh_stall[ch] += model_.refresh_stall_cycles(ch);
        c.channel_bytes[ch] += model_.bytes(ch);
    }
    c.row_hits += s.row_hits;
    c.row_misses += s.row_misses;
    c.row_conflicts += s.row_conflicts;
    c.acts += s.acts;
    c.refreshes += s.refreshes;
    c.reads += s.reads;
    c.writes += s.writes;
    c.read_latency_sum += s.read_latency_sum;
    c.read_latency_count += read_bursts_;
}

}  // namespace gpusim::gpu
