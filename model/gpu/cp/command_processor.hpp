#pragma once

// The command processor: fetches the host's command buffers from GPU memory
// through the L2 (prefetching ahead), decodes their packets, runs state and
// copies through the functional GPU and the copy engine, and launches each
// draw into the pipe: to vertex fetch, primitive assembly and (patches) the
// tessellator. It waits for a draw to leave the ROP (the blocks' progress
// tells it) before it decodes the next packet, so per-draw figures are exact
// differences of the statistics. How each draw is timed is its draw policy's
// choice (gpu/policy): the DRAM model, estimation from a representative, or
// a frame skipped by frame sampling.

#include <memory>

#include "func/pipeline.hpp"
#include "gpu/common/interval.hpp"
#include "gpu/cp/copy_engine.hpp"
#include "gpu/cp/params.hpp"
#include "gpu/policy/draw_policy.hpp"

namespace gpusim::gpu {

GPUSIM_STALLS(CpStall, Fetch, Draw, Copy)

struct CommandProcessorStats {
    Counter packets;          // "cp.packets"
    BlockTime<CpStall> time;  // busy: decoding packets
};

class CommandProcessor : public sc_core::sc_module, public MemSink, public ProgressListener {
  public:
    CommandProcessor(sc_core::sc_module_name n, Context& ctx, const CommandProcessorParams& p,
                     const CopyEngineParams& copy, uint32_t cores, func::FunctionalGpu& f,
                     DrawPolicy& policy);

    sc_core::sc_fifo_in<Submission> in;
    sc_core::sc_fifo_out<DrawJob> to_vertex_fetch, to_clip;
    sc_core::sc_port<sc_core::sc_fifo_out_if<DrawJob>, 1, sc_core::SC_ZERO_OR_MORE_BOUND>
        to_tessellator, to_geometry;
    MemPort memory;  // command fetch, constant loads and the copy engine's traffic (the L2)
    // Written-back before the memory behind them is read another way.
    sc_core::sc_port<Cleanable, 0> rop_caches;
    sc_core::sc_port<DramSelect> dram;

    void mem_response(uint64_t line, Tick) override;
    // Shaded vertex batches, the last fragment warp rasterized, warps retired.
    void write(const DrawProgress& p) override;

    // One per functional DrawRecord, one per presented frame, and the run.
    const std::vector<Interval>& draws() const { return draws_; }
    const std::vector<Interval>& frames() const { return frames_; }
    const Interval& total() const { return total_; }
    bool finished() const { return finished_; }
    const CommandProcessorStats& stats() const { return st_; }
    const CopyEngine& copy_engine() const { return copy_; }

  private:
    void run();
    void fetch_to(const Submission& s, uint64_t end);
    void charge(uint64_t cycles);
    void clean_rop_caches();
    void execute(const gcs::Packet& p);
    void draw(const gcs::DrawPkt& pkt);
    void end_frame();
    void skip(gcs::Packet&& p, int64_t rep);
    void add_extra(const Interval& iv);
    bool draw_complete() const;

    Context& ctx_;
    func::FunctionalGpu& f_;
    DrawPolicy& policy_;
    uint64_t packet_cycles_, draw_cycles_, prefetch_;
    uint32_t shift_, cores_;
    CommandProcessorStats st_;
    CopyEngine copy_;
    std::vector<uint8_t> arrived_;
    uint64_t requested_ = 0, consumed_ = 0;
    sc_core::sc_event fetch_ev_, draw_done_;
    // The draw in the pipe: its vertex batches shaded, fragment warps retired,
    // and (once rasterized) the warps it made.
    int64_t draw_ = -1;
    size_t batches_ = 0, batches_shaded_ = 0;
    uint64_t warps_retired_ = 0, warps_made_ = 0;
    bool rasterized_ = false;

    std::vector<Interval> draws_, frames_;
    Interval total_;
    bool finished_ = false;
    Interval frame_;
    uint32_t frame_no_ = 0;
    bool frame_detailed_ = false, frame_approximate_ = false;
    Snapshot extra_;  // extrapolated draws' statistics in this frame
    Tick extra_span_ = 0;
};

}  // namespace gpusim::gpu
