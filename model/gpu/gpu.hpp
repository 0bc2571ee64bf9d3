#pragma once

// The SystemC GPU: builds every block from a config, binds their queues,
// and runs a command stream through them. The host (the driver replaying
// the trace) writes command buffers into GPU memory; the command processor
// fetches and decodes them and runs the pipeline:
//
//   host -> command processor -> vertex fetch -> shader cores (vertex)
//        -> primitive assembly / clip / cull -> rasterizer (setup, Hi-Z,
//        early Z) -> shader cores (fragment) <-> texture units (L1)
//        -> ROP (colour and depth caches) -> L2 -> memory controller -> DRAM
//
// Draws run one at a time (the command processor waits for a draw to
// leave the ROP before it decodes the next packet), so per-draw figures are
// exact differences of the statistics.

#include <memory>

#include "config/config.hpp"
#include "func/pipeline.hpp"
#include "gpu/cache_module.hpp"
#include "gpu/fixed_function.hpp"
#include "gpu/memory_controller.hpp"
#include "gpu/shader_core.hpp"

namespace gpusim::gpu {

// A stretch of simulated time and the statistics at both ends. For a
// frame or draw that was not simulated but extrapolated, `level` is
// "estimated", the span and statistics are the representative's (scaled),
// and `from` names the representative.
struct Interval {
    Tick start = 0, end = 0;
    std::vector<uint64_t> before, after;
    std::string level = "detailed";  // detailed, approximate, mixed (a frame of both) or estimated
    int64_t from = -1;
    double scale = 1.0;
};

// What to simulate in detail, and how.
struct SamplingPlan {
    // Frame sampling: per frame, the representative simulated for it (itself
    // when simulated); empty for no frame sampling.
    std::vector<int64_t> frame_representative;
    bool draws = false;     // draw sampling
    bool adaptive = false;  // per draw: approximate unless its indicators say detailed
    double adaptive_dram_utilisation = 0.3;  // a draw whose DRAM buses were busier than this
    double adaptive_mshr_stall = 0.2;  // or whose L2 waited on full MSHRs for more of its time
    double adaptive_row_conflicts =
        1.0;  // or whose DRAM accesses (run detailed) conflicted more often (1: never)
    double adaptive_latency =
        1.5;  // or whose reads (run detailed) took longer than this many unloaded row misses
};

// The adaptive mode's decision for one draw, and why.
struct AdaptiveChoice {
    size_t draw = 0;
    bool detailed = false;
    std::string reason;
};

class CommandProcessor;
class Host;

// What a trace uses, from a pass through its command stream: the GPU builds
// only those blocks.
struct TraceUsage {
    bool textures = true;       // some program declares a sampler
    bool tessellation = false;  // some draw draws patches
};

// `gpusim run --timeline`: windows of `interval_cycles` core cycles, at most
// `max_windows` of them (neighbours merge past that), per-draw spans unless
// there are more than `max_draws` draws, when they become per-frame, and the
// first `max_batches` batch spans and warp lifetimes.
struct TimelineOptions {
    uint64_t interval_cycles = 1000;
    size_t max_windows = 4096;
    size_t max_draws = 20000;
    size_t max_batches = 100000;  // batch spans and warp lifetimes kept (0: none)
};

class TimelineWindows;

class Gpu {
  public:
    Gpu(const config::GpuConfig& cfg, func::FunctionalGpu& functional,
        const TraceUsage& usage = {});
    ~Gpu();

    // Runs the simulation; `produce` sends every packet of the command
    // stream to the sink it is given (it runs in the host's thread).
    void run(std::function<void(gcs::PacketSink&)> produce, const SamplingPlan& plan = {});
    const SamplingPlan& plan() const { return plan_; }
    const std::vector<AdaptiveChoice>& adaptive_choices() const { return choices_; }

    const Context& context() const { return ctx_; }
    const config::GpuConfig& config() const { return cfg_; }
    const std::vector<Interval>& draws() const { return draws_; }  // one per functional DrawRecord
    const std::vector<Interval>& frames() const { return frames_; }  // one per presented frame
    const Interval& total() const { return total_; }
    const dram::Params& dram() const { return dram_; }
    uint32_t channels() const { return dram_.org.channels; }
    // The blocks it built and how they connect, for `gpusim run --topology`.
    std::string topology() const;
    // Every block instantiated, in the order it was built.
    std::vector<std::string> blocks_built() const;

    std::vector<uint64_t> snapshot();

    // Records a timeline during run(); call before it. Not with sampling.
    void enable_timeline(const TimelineOptions& o);
    // Chrome / Perfetto trace-event JSON of the run.
    void write_timeline(const std::string& path) const;
    void timeline_sample();  // called by the time observer

  private:
    friend class CommandProcessor;
    config::GpuConfig cfg_;
    func::FunctionalGpu& f_;
    TraceUsage usage_;
    Context ctx_;
    dram::Params dram_;
    std::unique_ptr<EventQueue> events_;
    std::unique_ptr<MemoryController> mc_;
    std::unique_ptr<CacheModule> l2_, color_, depth_;
    std::vector<std::unique_ptr<ShaderCore>> cores_;
    std::unique_ptr<Distributor> vf_dist_, rs_dist_;
    std::unique_ptr<Rop> rop_;
    std::unique_ptr<Rasterizer> rs_;
    std::unique_ptr<PrimitiveAssembly> pa_;
    std::unique_ptr<Distributor> ts_dist_;
    std::unique_ptr<Tessellator> ts_;
    std::unique_ptr<VertexFetch> vf_;
    std::unique_ptr<CommandProcessor> cp_;
    std::unique_ptr<Host> host_;
    std::vector<Interval> draws_, frames_;
    Interval total_;
    SamplingPlan plan_;
    std::vector<AdaptiveChoice> choices_;
    // The timeline: counters (stat indices) and gauges sampled per window.
    std::unique_ptr<TimelineOptions> tl_opts_;
    std::unique_ptr<TimelineWindows> tl_;
    std::vector<size_t> tl_counters_;
    std::vector<std::string> tl_counter_names_;
    struct Gauge {
        std::string track, name;
        std::function<double()> read;
    };
    std::vector<Gauge> tl_gauges_;
};

}  // namespace gpusim::gpu
