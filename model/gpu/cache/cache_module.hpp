#pragma once

// A cache block in the timing model: the tag array and MSHRs of
// mem::Cache, a lookup port that takes `ports` requests per clock, a hit
// latency, and a memory below it (another cache or the memory controller)
// on its `below` port. Used for the texture L1s, the vertex L1, the ROP
// colour and depth caches and the shared L2. Counts lookups, hits, misses,
// MSHR merges, bytes and write-backs per client.

#include <array>
#include <deque>

#include "gpu/cache/params.hpp"
#include "gpu/protocol.hpp"
#include "mem/cache.hpp"

namespace gpusim::gpu {

#define GPUSIM_CACHE_CLIENT_STATS(X)                                                      \
    X(lookups, "requests", "lookups")                                                     \
    X(hits, "requests", "lookups that hit")                                               \
    X(misses, "requests", "lookups that missed and allocated an MSHR or a line")          \
    X(mshr_merges, "requests", "misses merged into an outstanding miss to the same line") \
    X(bytes, "bytes", "bytes served to this client (lookups times the line size)")        \
    X(fill_bytes, "bytes", "bytes filled from the level below")                           \
    X(writeback_bytes, "bytes", "dirty bytes written back to the level below")
struct CacheClientStats {
    GPUSIM_STATS(GPUSIM_CACHE_CLIENT_STATS)
};

GPUSIM_STALLS(CacheStall, MshrFull)

struct CacheStats {
    std::array<CacheClientStats, kClients> client;  // "NAME.CLIENT.*"
    // A texture cache's fills by the filter mode of the lookup that missed
    // ("NAME.texture.MODE.fill_bytes"; declared only for texture caches).
    std::array<Counter, 4> texture_mode_fill_bytes;
    BlockTime<CacheStall> time;  // busy: the lookup port was busy
};

class CacheModule : public sc_core::sc_module, public MemTarget, public Cleanable, public MemSink {
  public:
    // `group`: the report's name for caches like it (default: its own).
    CacheModule(sc_core::sc_module_name name, Context& ctx, const Clock& clk, const CacheParams& p,
                const std::string& group = "");

    MemPort below;

    Tick request(const MemRequest& r, Tick at) override;
    void mem_response(uint64_t line, Tick at) override;
    // Writes every dirty line back below (posted) and keeps them clean.
    void clean(Tick at) override;

    const mem::Cache& tags() const { return cache_; }
    uint32_t line_bytes() const { return p_.geometry.line_bytes; }
    const CacheStats& stats() const { return st_; }

  private:
    struct Waiter {
        MemRequest r;
        Tick at;
    };
    Tick port(Tick at);
    Tick process(const MemRequest& r, Tick at, bool deferred);
    void write_back(uint64_t line, Client c, Tick at);

    Context& ctx_;
    const Clock& clk_;
    CacheParams p_;
    mem::Cache cache_;
    mem::Mshrs<Waiter> mshrs_;
    std::deque<Waiter> blocked_;  // waiting for a free MSHR
    std::vector<Waiter> spare_;   // storage for the next completed miss's waiters
    Tick blocked_since_ = 0;
    Tick port_free_ = 0;
    uint64_t port_slot_ = 0;  // lookups taken in the current cycle
    CacheStats st_;
};

}  // namespace gpusim::gpu
