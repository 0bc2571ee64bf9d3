#pragma once

// The fixed-function blocks of the timing model, each an sc_module with
// its own thread, joined by bounded queues:
//   VertexFetch        index and attribute fetch through the vertex L1,
//                      attributes per clock; sends vertex batches to the cores
//   Tessellator        (tessellated draws) sends control warps to the cores
//                      as their patches' vertices are shaded, generates each
//                      patch's domain points and primitives in order (points
//                      and primitives per clock, a bounded patch buffer
//                      ahead of it and a bounded primitive buffer behind it),
//                      and sends evaluation batches to the cores
//   PrimitiveAssembly  waits for the vertices a primitive needs, then
//                      assembles, clips and culls it (primitives per clock)
//   Rasterizer         triangle setup, traversal in quads, Hi-Z and early-Z
//                      rates, the depth cache for early Z; sends fragment
//                      warps to the cores
//   Rop                in-order late Z, blending and colour writes through
//                      the colour and depth caches, pixels per clock
// The functional work of each is the DrawRun stage it calls.

#include <map>
#include <memory>

#include "config/config.hpp"
#include "gpu/cache_module.hpp"
#include "gpu/protocol.hpp"

namespace gpusim::gpu {

class ShaderCore;

// Round-robin dispatch of warps to the cores' input queues; a producer
// blocks while every queue is full.
class Distributor {
  public:
    explicit Distributor(std::vector<sc_core::sc_fifo<WarpJob>*> queues)
        : queues_(std::move(queues)) {}
    // Returns the cycles waited for room (back-pressure from the cores).
    uint64_t send(const WarpJob& j, const Clock& clk);

  private:
    std::vector<sc_core::sc_fifo<WarpJob>*> queues_;
    size_t next_ = 0;
};

// Counts outstanding memory requests of one block and wakes its thread
// when they are all back.
class MemWaiter : public MemSink {
  public:
    void request(MemTarget& t, const MemRequest& r, Tick at);
    // Blocks until every request is back; returns when (now).
    void wait_all();
    void mem_response(uint64_t, Tick) override;

  private:
    uint32_t outstanding_ = 0;
    Tick ready_ = 0;
    sc_core::sc_event ev_;
};

class VertexFetch : public sc_core::sc_module {
  public:
    VertexFetch(sc_core::sc_module_name n, Context& ctx, const config::GpuConfig& cfg,
                MemTarget* l2, Distributor& cores);
    sc_core::sc_fifo<DrawJob> in;

  private:
    void run();
    Context& ctx_;
    uint32_t rate_;
    CacheModule l1_;
    Distributor& cores_;
    MemWaiter mem_;
    std::vector<std::unique_ptr<MemWaiter>> batch_mem_;  // one per batch in flight
    Block* block_;
};

class PrimitiveAssembly : public sc_core::sc_module {
  public:
    PrimitiveAssembly(sc_core::sc_module_name n, Context& ctx, const config::GpuConfig& cfg,
                      sc_core::sc_fifo<PrimWork>& out);
    sc_core::sc_fifo<DrawJob> in;
    // A vertex batch of the current draw is shaded.
    void vertex_done(DrawState* d, size_t batch);
    // An evaluation batch is shaded, or the tessellator made primitives.
    void evaluation_done(DrawState* d, size_t batch);
    void tessellator_progress() { vertices_.notify(sc_core::SC_ZERO_TIME); }
    // Told whenever primitive assembly takes a tessellated primitive.
    std::function<void()> on_take;

  private:
    void run();
    Context& ctx_;
    double per_prim_;
    uint32_t line_shift_;
    sc_core::sc_fifo<PrimWork>& out_;
    sc_core::sc_event vertices_;
    Block* block_;
};

class Tessellator : public sc_core::sc_module {
  public:
    Tessellator(sc_core::sc_module_name n, Context& ctx, const config::GpuConfig& cfg,
                Distributor& cores, PrimitiveAssembly& pa);
    sc_core::sc_fifo<DrawJob> in;
    // Progress it waits on: vertex batches and control warps shaded,
    // primitives taken by primitive assembly.
    void control_done(DrawState* d, size_t warp);
    void progress() { progress_.notify(sc_core::SC_ZERO_TIME); }

  private:
    void run();
    Context& ctx_;
    double per_point_, per_prim_;
    size_t patch_buffer_, output_buffer_;
    Distributor& cores_;
    PrimitiveAssembly& pa_;
    sc_core::sc_event progress_;
    Block* block_;
    uint64_t *patches_, *discarded_, *points_, *prims_, *control_warps_, *evaluation_batches_;
};

class Rasterizer : public sc_core::sc_module {
  public:
    Rasterizer(sc_core::sc_module_name n, Context& ctx, const config::GpuConfig& cfg,
               CacheModule& depth, Distributor& cores, std::function<void(DrawState*)> progress);
    sc_core::sc_fifo<PrimWork> in;

  private:
    void run();
    Context& ctx_;
    double tri_rate_;
    uint32_t quad_rate_, hiz_rate_, early_rate_;
    CacheModule& depth_;
    Distributor& cores_;
    std::function<void(DrawState*)> progress_;
    MemWaiter mem_;
    Block* block_;
};

class Rop : public sc_core::sc_module {
  public:
    Rop(sc_core::sc_module_name n, Context& ctx, const config::GpuConfig& cfg, CacheModule& color,
        CacheModule& depth, std::function<void(DrawState*)> progress);
    sc_core::sc_fifo<FragmentDone> in;
    void begin_draw() { next_ = 0; }

  private:
    void run();
    void retire(const FragmentDone& f);
    Context& ctx_;
    uint32_t px_rate_, blend_rate_;
    CacheModule &color_, &depth_;
    std::function<void(DrawState*)> progress_;
    std::map<uint64_t, FragmentDone> waiting_;  // shaded out of order, by sequence
    uint64_t next_ = 0;
    MemWaiter mem_;
    Block* block_;
    uint64_t *pixels_, *blended_, *ztests_;
};

}  // namespace gpusim::gpu
