#pragma once

// Vertex fetch: a draw's index buffer, then each vertex batch's attributes
// through the vertex L1 (its `memory` port reaches the L2), attributes per
// clock, with up to batches_in_flight batches' fetches outstanding; batches
// go to the cores in order as their data arrives.

#include <memory>

#include "gpu/cache/cache_module.hpp"
#include "gpu/common/ports.hpp"
#include "gpu/vertex_fetch/params.hpp"

namespace gpusim::gpu {

GPUSIM_STALLS(VertexFetchStall, Memory, Output)

class VertexFetch : public sc_core::sc_module {
  public:
    VertexFetch(sc_core::sc_module_name n, Context& ctx, const VertexFetchParams& p);

    sc_core::sc_fifo_in<DrawJob> in;
    WarpPort to_cores;
    MemPort memory;  // the vertex L1's level below

    const BlockTime<VertexFetchStall>& time() const { return time_; }
    CacheModule& l1() { return l1_; }
    const CacheModule& l1() const { return l1_; }

  private:
    void run();
    Context& ctx_;
    uint32_t rate_;
    CacheModule l1_;
    Distributor cores_;
    MemWaiter mem_;
    std::vector<std::unique_ptr<MemWaiter>> batch_mem_;  // one per batch in flight
    BlockTime<VertexFetchStall> time_;                   // busy: fetching attributes
};

}  // namespace gpusim::gpu
