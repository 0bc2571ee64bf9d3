#pragma once

// A cache block in the timing model: the tag array and MSHRs of
// mem::Cache, a lookup port that takes `ports` requests per clock, a hit
// latency, and a memory below it (another cache or the memory controller).
// Used for the texture L1s, the vertex L1, the ROP colour and depth caches
// and the shared L2. Counts lookups, hits, misses, MSHR merges, bytes and
// write-backs per client.

#include <array>
#include <deque>

#include "gpu/sim.hpp"
#include "mem/cache.hpp"

namespace gpusim::gpu {

struct CacheParams {
    mem::CacheGeometry geometry;
    uint32_t latency = 1;  // cycles, hit
    uint32_t ports = 1;    // lookups per cycle
    uint32_t mshrs = 16;
    Client owner =
        Client::Other;  // whose lines these are (for write-backs from single-client caches)
};

// Cache parameters from config values (replacement "lru" or "fifo").
inline CacheParams cache_params(uint64_t kb, uint64_t ways, uint64_t line,
                                const std::string& replacement, uint64_t latency, uint64_t ports,
                                uint64_t mshrs, Client owner) {
    CacheParams p;
    p.geometry = {uint32_t(kb * 1024), uint32_t(ways), uint32_t(line),
                  replacement == "fifo" ? mem::Replacement::FIFO : mem::Replacement::LRU};
    p.latency = uint32_t(latency);
    p.ports = uint32_t(ports);
    p.mshrs = uint32_t(mshrs);
    p.owner = owner;
    return p;
}

class CacheModule : public sc_core::sc_module, public MemTarget, public MemSink {
  public:
    CacheModule(sc_core::sc_module_name name, Context& ctx, const Clock& clk, const CacheParams& p,
                MemTarget* below);

    Tick request(const MemRequest& r, Tick at) override;
    void mem_response(uint64_t line, Tick at) override;

    // Writes every dirty line back below (posted) and keeps them clean.
    void clean(Tick at);
    const mem::Cache& tags() const { return cache_; }
    uint32_t line_bytes() const { return p_.geometry.line_bytes; }

  private:
    struct Waiter {
        MemRequest r;
        Tick at;
    };
    struct PerClient {
        uint64_t *lookups, *hits, *misses, *merges, *bytes, *fills, *writebacks;
    };
    Tick port(Tick at);
    Tick process(const MemRequest& r, Tick at, bool deferred);
    void write_back(uint64_t line, Client c, Tick at);

    Context& ctx_;
    const Clock& clk_;
    CacheParams p_;
    MemTarget* below_;
    mem::Cache cache_;
    mem::Mshrs<Waiter> mshrs_;
    std::deque<Waiter> blocked_;  // waiting for a free MSHR
    std::vector<Waiter> spare_;   // storage for the next completed miss's waiters
    Tick blocked_since_ = 0;
    Tick port_free_ = 0;
    uint64_t port_slot_ = 0;  // lookups taken in the current cycle
    std::array<PerClient, kClients> pc_{};
    std::array<uint64_t*, 4> mode_fill_{};  // texture caches: fill bytes by filter mode
    Block* block_ = nullptr;
    uint64_t* mshr_full_ = nullptr;
};

}  // namespace gpusim::gpu
