#pragma once

// The command processor: fetches the host's command buffers from GPU memory
// through the L2 (prefetching ahead), decodes their packets, runs state and
// copies through the functional GPU and the copy engine, and launches each
// draw into the pipe: to vertex fetch, primitive assembly and (patches) the
// tessellator. It keeps up to `draws_in_flight` draws in the pipe (the
// blocks' progress tells it when each is done) and retires them in order.
// At 1, each draw leaves the ROP before the next packet is decoded.
//
// Ordering, where GL requires it (each draw carries its own state, so
// state packets never wait):
// - a draw whose reads (index, vertex, uniform, texture memory) overlap an
//   earlier draw's render targets, or whose targets overlap an earlier
//   draw's reads, waits for that draw to leave the pipe (render to texture);
// - an upload, a surface write or a clear waits for the draws that read or
//   write the memory it writes;
// - mipmap generation, surface copies (glBlitFramebuffer, resolves),
//   snapshots and presents wait for every draw;
// - a draw timed another way than those in flight (adaptive's DRAM model,
//   an estimated draw) waits for them too;
// - per pixel, the ROP retires warps in rasterization order over all draws,
//   and primitive assembly's early tests wait for an earlier draw that
//   tests the same depth or stencil buffer late (DrawState::depth_after).
//
// Per-draw figures with draws overlapping: a draw's span is from its launch
// to its retirement (spans of draws in flight together overlap); the busy
// cycles of every block that works per draw are those done for it; every
// other statistic (stalls, caches, DRAM) is what happened after the draw
// before it retired, up to its own retirement, so a frame's figures are the
// sum of its draws' and of the work between them. How each draw is timed is
// its draw policy's choice (gpu/policy): the DRAM model, estimation from a
// representative, or a frame skipped by frame sampling.

#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <optional>

#include "func/pipeline.hpp"
#include "gpu/common/interval.hpp"
#include "gpu/cp/copy_engine.hpp"
#include "gpu/cp/params.hpp"
#include "gpu/policy/draw_policy.hpp"

namespace gpusim::gpu {

// Draw: the pipe holds draws_in_flight draws. Order: an ordering rule
// holds the next packet (see above).
GPUSIM_STALLS(CpStall, Fetch, Draw, Order, Copy)

struct CommandProcessorStats {
    Counter packets;          // "cp.packets"
    BlockTime<CpStall> time;  // busy: decoding packets
};

class CommandProcessor : public sc_core::sc_module,
                         public MemSink,
                         public ProgressListener,
                         public DrawRetirement {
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
    const RecordLog<Interval>& draws() const { return draws_; }
    void release_draws_before(size_t n) { draws_.release_before(n); }
    // Told each frame's number once its figures are final (at its present).
    std::function<void(uint32_t)> on_frame;
    const DrawTally& draw_tally() const { return tally_; }
    // A timer query's start and end (a TIMESTAMP counter: its time, twice),
    // each when every command before it was done; null if it did not run
    // on the timing model (a frame sampling left out) or has not ended.
    std::optional<std::pair<Tick, Tick>> query_time(uint64_t number) const;
    void forget_query(uint64_t number) { query_times_.erase(number); }
    const std::vector<Interval>& frames() const { return frames_; }
    const Interval& total() const { return total_; }
    bool finished() const { return finished_; }
    const CommandProcessorStats& stats() const { return st_; }
    const CopyEngine& copy_engine() const { return copy_; }

    bool retired(int64_t draw) const override { return draw <= retired_upto_; }
    const sc_core::sc_event& retired_event() const override { return retired_ev_; }
    void rop_starts(int64_t draw) override { take_snapshots(draw - 1); }

  private:
    // A draw in the pipe.
    struct Flight {
        std::unique_ptr<func::DrawRun> run;
        DrawState state;
        DrawInfo info;
        DramModel model = DramModel::Detailed;
        Interval iv;
    };
    void run();
    void retire_loop();
    // Takes the snapshots waiting on draws up to `draw` (they follow it in
    // the command stream, and every draw up to it has drawn all its pixels).
    void take_snapshots(int64_t draw);
    // Retires the oldest draws while they are complete.
    void retire_complete();
    // Waits, retiring draws as they complete, until `done()`; charges the wait to `why`.
    void wait_draws(const std::function<bool()>& done, CpStall why);
    void drain();  // every draw in flight
    // Waits for every draw in flight that reads or writes [address, address + bytes).
    void order_write(uint64_t address, uint64_t bytes);
    void fetch_to(const Submission& s, uint64_t end);
    void charge(uint64_t cycles);
    void clean_rop_caches();
    void execute(const gcs::Packet& p);
    void draw(const gcs::DrawPkt& pkt);
    void end_frame();
    void skip(gcs::Packet&& p, int64_t rep);
    void add_extra(const Interval& iv);
    // A query packet, on the functional GPU and, for a timer, stamped with
    // the time; queries_ holds those waiting for the draws before them.
    void run_query(const gcs::QueryPkt& q);
    std::deque<std::pair<int64_t, gcs::QueryPkt>> queries_;
    struct QueryTime {
        std::optional<Tick> begin, end;
    };
    std::map<uint64_t, QueryTime> query_times_;

    Context& ctx_;
    func::FunctionalGpu& f_;
    DrawPolicy& policy_;
    uint64_t packet_cycles_, draw_cycles_, prefetch_;
    uint32_t shift_, cores_, max_in_flight_;
    CommandProcessorStats st_;
    CopyEngine copy_;
    std::vector<uint8_t> arrived_;
    uint64_t requested_ = 0, consumed_ = 0;
    sc_core::sc_event fetch_ev_, draw_done_, retired_ev_;
    std::deque<std::unique_ptr<Flight>> flight_;  // oldest first
    bool main_waiting_ = false;                   // the decoding thread retires draws itself
    int64_t retired_upto_ = -1;                   // the last draw retired
    Tick last_retired_at_ = 0;
    // Snapshots after draw `first` still in the pipe, in command order.
    std::deque<std::pair<int64_t, gcs::SnapshotPkt>> snapshots_;

    RecordLog<Interval> draws_;
    std::vector<Interval> frames_;
    DrawTally tally_;
    Interval total_;
    bool finished_ = false;
    Interval frame_;
    uint32_t frame_no_ = 0;
    bool frame_detailed_ = false, frame_approximate_ = false;
    Snapshot extra_;  // extrapolated draws' statistics in this frame
    Tick extra_span_ = 0;
};

}  // namespace gpusim::gpu
