// gpusim dram REQUEST_TRACE: the DRAM model on its own, on a request trace
// in the common DRAM-simulator format ("0xADDRESS READ|WRITE CYCLE", cycles
// of the DRAM command clock), issued in order.

#include <fmt/core.h>

#include <algorithm>

#include "app/commands.hpp"
#include "config/gpu_params.hpp"
#include "dram/dram.hpp"

namespace gpusim::app {

Runner add_dram(CLI::App& app) {
    auto* cmd = app.add_subcommand(
        "dram", "Run a DRAM request trace through the memory controller and DRAM model");
    struct Opts {
        std::string trace;
        bool json = false;
        ConfigOptions cfg;
    };
    auto o = std::make_shared<Opts>();
    cmd->add_option("trace", o->trace, "request trace: lines of 0xADDRESS READ|WRITE CYCLE")
        ->required();
    cmd->add_flag("--json", o->json, "print the results as JSON");
    o->cfg.add(cmd);
    return [o] {
        const config::GpuConfig c = o->cfg.build();
        const dram::Params p = config::dram_params(c);
        dram::TraceResult r = dram::run_trace(p, o->trace);
        const dram::Stats& s = r.stats;
        auto lat = s.read_latencies;
        std::sort(lat.begin(), lat.end());
        auto pct = [&](double q) -> double {
            if (lat.empty()) return 0;
            return lat[std::min(lat.size() - 1, size_t(q * double(lat.size() - 1) + 0.5))];
        };
        const double tck_ns = p.org.tck_ps / 1000.0;
        const double secs = double(r.cycles) * tck_ns * 1e-9;
        const double bytes = double(s.read_bytes + s.write_bytes);
        const double gbps = secs > 0 ? bytes / secs / 1e9 : 0.0;
        const double avg = s.reads ? double(s.read_latency_sum) / double(s.reads) : 0.0;
        const uint64_t accesses = s.row_hits + s.row_misses + s.row_conflicts;
        auto rate = [&](uint64_t n) { return accesses ? double(n) / double(accesses) : 0.0; };
        if (o->json) {
            fmt::print(
                "{{\"requests\": {}, \"reads\": {}, \"writes\": {}, \"cycles\": {}, \"tck_ns\": "
                "{}, \"bandwidth_gbps\": {:.4f}, "
                "\"peak_gbps\": {:.4f}, \"read_latency_avg_cycles\": {:.3f}, "
                "\"read_latency_p50_cycles\": {}, "
                "\"read_latency_p90_cycles\": {}, \"read_latency_p99_cycles\": {}, \"row_hits\": "
                "{}, \"row_misses\": {}, "
                "\"row_conflicts\": {}, \"forwarded_reads\": {}, \"refreshes\": {}, "
                "\"refresh_stall_cycles\": {}, "
                "\"queue_full_cycles\": {}}}\n",
                r.requests, s.reads, s.writes, r.cycles, tck_ns, gbps, p.org.peak_gbps(), avg,
                pct(0.5), pct(0.9), pct(0.99), s.row_hits, s.row_misses, s.row_conflicts,
                s.forwarded_reads, s.refreshes, s.refresh_stall_cycles, r.queue_full_cycles);
            return 0;
        }
        fmt::print(
            "{}: {} requests ({} reads, {} writes, {} reads from the write queue) on {} ({} "
            "channels)\n",
            o->trace, r.requests, s.reads, s.writes, s.forwarded_reads, c.dram_preset,
            p.org.channels);
        fmt::print("cycles            {} tCK ({:.3f} us at tCK {:.3f} ns)\n", r.cycles, secs * 1e6,
                   tck_ns);
        fmt::print("bandwidth         {:.2f} GB/s of {:.2f} GB/s peak ({:.1f}%)\n", gbps,
                   p.org.peak_gbps(),
                   p.org.peak_gbps() > 0 ? 100.0 * gbps / p.org.peak_gbps() : 0.0);
        fmt::print(
            "read latency      avg {:.1f}, p50 {}, p90 {}, p99 {} cycles; avg {:.1f}, p50 {:.1f}, "
            "p90 {:.1f}, p99 {:.1f} ns\n",
            avg, pct(0.5), pct(0.9), pct(0.99), avg * tck_ns, pct(0.5) * tck_ns, pct(0.9) * tck_ns,
            pct(0.99) * tck_ns);
        fmt::print(
            "row buffer        hits {} ({:.1f}%), misses {} ({:.1f}%), conflicts {} ({:.1f}%)\n",
            s.row_hits, 100 * rate(s.row_hits), s.row_misses, 100 * rate(s.row_misses),
            s.row_conflicts, 100 * rate(s.row_conflicts));
        fmt::print("refresh           {} refreshes, {} cycles of requests waiting on them\n",
                   s.refreshes, s.refresh_stall_cycles);
        fmt::print("queue full        {} cycles the trace waited for queue space\n",
                   r.queue_full_cycles);
        return 0;
    };
}

}  // namespace gpusim::app
