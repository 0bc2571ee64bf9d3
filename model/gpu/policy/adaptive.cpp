#include "gpu/policy/adaptive.hpp"

#include <fmt/format.h>

namespace gpusim::gpu {

DrawChoice Adaptive::choose(const DrawInfo& d) {
    auto it = kinds_.find(d.key);
    if (it == kinds_.end()) {
        why_ = "first of its kind: run detailed to learn its indicators";
        return {false, DramModel::Detailed};
    }
    why_ = it->second.why;
    return {false, it->second.detailed ? DramModel::Detailed : DramModel::Approximate};
}

void Adaptive::observe(const DrawInfo& d, const func::DrawRecord&, const Interval& iv,
                       DramModel ran) {
    const bool detailed = ran == DramModel::Detailed;
    uint64_t bus = 0;
    for (const DramChannelStats& ch : dram_.channel) bus += iv[ch.time.busy()];
    const uint32_t channels = dp_.org.channels;
    const double mem_cycles = double(ctx_.mem.cycle_of(iv.end - iv.start)) * channels;
    const double core_cycles = double(ctx_.core.cycle_of(iv.end - iv.start));
    const double util = mem_cycles > 0 ? double(bus) / mem_cycles : 0.0;
    const double mshr =
        core_cycles > 0 ? double(iv[l2_.time.stall(CacheStall::MshrFull)]) / core_cycles : 0.0;
    const uint64_t hits = iv[dram_.row_hits], misses = iv[dram_.row_misses],
                   conflicts = iv[dram_.row_conflicts];
    const double conflict_rate =
        hits + misses + conflicts ? double(conflicts) / double(hits + misses + conflicts) : 0.0;
    // Loaded read latency (queueing included) against an unloaded row miss
    // (tRCD + CL + the burst).
    const uint64_t reads = iv[dram_.reads];
    const dram::Timing& dt = dp_.t;
    const double unloaded = double(dt.rcd + dt.cl + dt.burst);
    const double loaded =
        reads ? double(iv[dram_.read_latency_sum] + iv[dram_.queue_full_cycles]) / double(reads)
              : 0.0;
    const double latency = loaded / unloaded;
    const bool hot = util > p_.dram_utilisation || mshr > p_.mshr_stall ||
                     (detailed && (conflict_rate > p_.row_conflicts || latency > p_.latency));
    // A kind of draw found hot stays detailed.
    auto [it, fresh] = kinds_.try_emplace(d.key);
    Kind& k = it->second;
    if (!k.detailed) {
        k.detailed = hot;
        k.why = fmt::format(
            "the last draw of its kind ran {}: DRAM buses {:.0f}% busy, {:.0f}% row "
            "conflicts, reads {:.2f}x the unloaded "
            "latency, L2 out of MSHRs {:.0f}% of its time ({} the thresholds)",
            detailed ? "detailed" : "approximate", 100 * util, 100 * conflict_rate, latency,
            100 * mshr, hot ? "over" : "under");
    }
    choices_.push_back({d.index, detailed, why_});
}

}  // namespace gpusim::gpu
