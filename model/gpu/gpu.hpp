#pragma once

// The SystemC GPU: one builder (Gpu's constructor) makes the blocks a
// config and a trace need, binds their ports, and records each connection
// in a Topology; run() runs a command stream through them. The host (the
// driver replaying the trace) writes command buffers into GPU memory; the
// command processor fetches and decodes them and runs the pipeline:
//
//   host -> command processor -> vertex fetch -> shader cores (vertex)
//        [-> tessellator -> shader cores (control) -> tessellator
//            -> shader cores (evaluation)]
//        -> primitive assembly / clip / cull -> rasterizer (setup, Hi-Z,
//        early Z) -> shader cores (fragment) <-> texture units (L1)
//        -> ROP (colour and depth caches) -> L2 -> memory controller -> DRAM
//
// Each block lives in its folder (gpu/<block>/: its parameters, its
// statistics and its module), talks through the protocol of
// gpu/protocol.hpp, and is timed by the draw policy the config chose
// (gpu/policy).

#include <functional>
#include <memory>
#include <optional>

#include "config/gpu_params.hpp"
#include "func/pipeline.hpp"
#include "gpu/common/interval.hpp"
#include "gpu/common/topology.hpp"
#include "gpu/policy/draw_policy.hpp"
#include "gpu/protocol.hpp"

namespace gpusim::gpu {

class CacheModule;
class CommandProcessor;
class Host;
class MemoryController;
class PrimitiveAssembly;
class Rasterizer;
class Rop;
class ShaderCore;
class Tessellator;
class GeometryFront;
struct GeometryStats;
class TimelineWindows;
class VertexFetch;
template <typename T>
class SharedFifo;
struct CacheStats;
struct CommandProcessorStats;
struct DramStats;
struct RopStats;
struct ShaderCoreStats;
struct TessellatorStats;
struct TextureUnitStats;

// What a trace uses, from a pass through its command stream: the GPU builds
// only those blocks.
struct TraceUsage {
    bool textures = true;       // some program declares a sampler
    bool tessellation = false;  // some draw draws patches
    bool geometry = false;      // some program has a geometry shader
    // By gcs::Format: the formats of the textures the trace binds (their
    // traffic is counted per format).
    std::vector<bool> texture_formats;
};

// Frame sampling's choice, made before the run: per frame, the
// representative simulated for it (itself when simulated); empty for none.
struct SamplingPlan {
    std::vector<int64_t> frame_representative;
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

// Every block's statistics, typed, for the report: what it reads out of
// each Interval.
struct GpuStats {
    struct Cache {
        std::string group;  // the report's name: texture_l1 (every core's), vertex_l1, l2, ...
        bool l1 = false;    // next to a block (else the L2)
        const CacheStats* stats = nullptr;
    };
    const CommandProcessorStats* cp = nullptr;
    std::vector<const ShaderCoreStats*> cores;
    std::vector<const TextureUnitStats*> texture_units;  // none without texture units
    std::vector<Cache> caches;
    const CacheStats* l2 = nullptr;
    const DramStats* dram = nullptr;
    const RopStats* rop = nullptr;
    const TessellatorStats* tessellator = nullptr;  // none without a tessellator
    const GeometryStats* geometry = nullptr;        // none without a geometry front end
};

class Gpu {
  public:
    Gpu(const config::GpuParams& p, func::FunctionalGpu& functional, const TraceUsage& usage = {},
        const SamplingPlan& plan = {});
    ~Gpu();

    // Runs the simulation; `produce` sends every packet of the command
    // stream to the sink it is given (it runs in the host's thread).
    void run(std::function<void(gcs::PacketSink&)> produce);

    const Context& context() const { return ctx_; }
    const config::GpuParams& params() const { return p_; }
    const GpuStats& stats() const { return stats_; }
    const RecordLog<Interval>& draws() const;  // one per functional DrawRecord
    const DrawTally& draw_tally() const;
    // Told each frame's number once its figures (and its draws') are final.
    void on_frame(std::function<void(uint32_t)> fn);
    // Lets go of the figures of draws before number `n` (a streamed report
    // has written them). Not with a timeline, which reads them at the end.
    void release_draws_before(size_t n);
    // A timer query's start and end on the timing model (CommandProcessor::query_time).
    std::optional<std::pair<Tick, Tick>> query_time(uint64_t number) const;
    void forget_query(uint64_t number);
    const std::vector<Interval>& frames() const;  // one per presented frame
    const Interval& total() const { return total_; }
    const dram::Params& dram() const { return p_.dram; }
    uint32_t channels() const { return p_.dram.org.channels; }
    const Topology& topology() const { return topology_; }
    // The host threads shading vertex batches and fragment warps ahead, or
    // null (one thread).
    const ShadeAhead* shade_ahead() const { return shade_.get(); }
    // Every block instantiated, in the order it was built.
    std::vector<std::string> blocks_built() const;
    // Adaptive's per-draw choices; null at another fidelity.
    const std::vector<AdaptiveChoice>* adaptive_choices() const {
        return policy_->adaptive_choices();
    }

    // Records a timeline during run(); call before it. Not with sampling.
    void enable_timeline(const TimelineOptions& o);
    // Chrome / Perfetto trace-event JSON of the run.
    void write_timeline(const std::string& path) const;
    void timeline_sample();  // called by the time observer

  private:
    void build();
    void connect_cores();

    config::GpuParams p_;
    func::FunctionalGpu& f_;
    TraceUsage usage_;
    SamplingPlan plan_;
    Context ctx_;
    Topology topology_;
    GpuStats stats_;
    std::unique_ptr<DrawPolicy> policy_;
    std::unique_ptr<EventQueue> events_;
    std::unique_ptr<MemoryController> mc_;
    std::unique_ptr<CacheModule> l2_, color_, depth_;
    std::unique_ptr<Host> host_;
    std::unique_ptr<CommandProcessor> cp_;
    std::unique_ptr<Rop> rop_;
    std::vector<std::unique_ptr<ShaderCore>> cores_;
    std::unique_ptr<Rasterizer> rs_;
    std::unique_ptr<PrimitiveAssembly> pa_;
    std::unique_ptr<Tessellator> ts_;
    std::unique_ptr<GeometryFront> gs_;
    std::unique_ptr<VertexFetch> vf_;
    // The queues between blocks.
    std::unique_ptr<sc_core::sc_fifo<Submission>> submissions_;
    std::unique_ptr<sc_core::sc_fifo<DrawJob>> to_vf_, to_pa_, to_ts_, to_gs_;
    std::unique_ptr<sc_core::sc_fifo<PrimWork>> to_rs_;
    std::unique_ptr<SharedFifo<FragmentDone>> to_rop_;  // every core writes it
    std::vector<std::unique_ptr<SharedFifo<WarpJob>>> core_queues_;
    Interval total_;
    // The timeline: counters and gauges sampled per window.
    std::unique_ptr<TimelineOptions> tl_opts_;
    std::unique_ptr<TimelineWindows> tl_;
    std::vector<Counter> tl_counters_;
    std::vector<std::string> tl_counter_names_;
    struct Gauge {
        std::string track, name;
        std::function<double()> read;
    };
    std::vector<Gauge> tl_gauges_;
    // Last: the helper threads stop before the draws and warps they shade
    // for are let go.
    std::unique_ptr<ShadeAhead> shade_;
};

}  // namespace gpusim::gpu
