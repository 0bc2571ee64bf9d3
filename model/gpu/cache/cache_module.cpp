#include "gpu/cache/cache_module.hpp"

namespace gpusim::gpu {

CacheModule::CacheModule(sc_core::sc_module_name name, Context& ctx, const Clock& clk,
                         const CacheParams& p, const std::string& group)
    : sc_module(name),
      below("below"),
      ctx_(ctx),
      clk_(clk),
      p_(p),
      cache_(p.geometry),
      mshrs_(p.mshrs) {
    const std::string n = basename();
    for (size_t c = 0; c < kClients; ++c)
        st_.client[c].declare(ctx.stats, n + "." + gcs::client_name(Client(c)));
    if (p.owner == Client::Texture)
        for (size_t m = 0; m < 4; ++m)
            st_.texture_mode_fill_bytes[m] = ctx.stats.add(
                n + ".texture." + func::filter_mode_name(func::FilterMode(m)) + ".fill_bytes",
                "bytes", "bytes filled from the level below for lookups filtered this way");
    st_.time = ctx.block<CacheStall>(n, clk, "the lookup port was busy", group, true);
}

Tick CacheModule::port(Tick at) {
    // `ports` lookups per cycle: each takes the next free slot at or after `at`.
    Tick t = std::max(at, port_free_);
    t = clk_.edge_at_or_after(t);
    if (t > port_free_) {
        port_free_ = t;
        port_slot_ = 0;
    }
    if (++port_slot_ >= p_.ports) {
        port_free_ = t + clk_.period;
        port_slot_ = 0;
        ++st_.time.busy();
    }
    return t;
}

Tick CacheModule::request(const MemRequest& r, Tick at) {
    return process(r, at, false);
}

Tick CacheModule::process(const MemRequest& r, Tick at, bool deferred) {
    CacheClientStats& cs = st_.client[size_t(r.client)];
    const Tick t = port(at);
    const Tick hit_at = t + Tick(p_.latency) * clk_.period;
    ++cs.lookups;
    cs.bytes += p_.geometry.line_bytes;
    auto done = [&](Tick when) {
        if (deferred && r.sink) ctx_.events->at(when, r.sink, r.tag);
        return deferred ? kNeverTick : when;
    };
    if (cache_.access(r.line, r.write)) {
        ++cs.hits;
        return done(hit_at);
    }
    if (r.write && r.full_line && !mshrs_.pending(r.line)) {
        // The whole line is written: allocate it without fetching it.
        ++cs.misses;
        const mem::Cache::Victim v = cache_.fill(r.line, true, uint8_t(r.client));
        if (v.valid && v.dirty) write_back(v.line, Client(v.owner), hit_at);
        return done(hit_at);
    }
    switch (mshrs_.add(r.line, {r, t})) {
        case mem::Mshrs<Waiter>::Result::Merged:
            ++cs.mshr_merges;
            return kNeverTick;
        case mem::Mshrs<Waiter>::Result::Full:
            ++cs.misses;
            if (blocked_.empty()) blocked_since_ = std::max(t, now_tick());
            blocked_.push_back({r, t});
            return kNeverTick;
        case mem::Mshrs<Waiter>::Result::Allocated:
            break;
    }
    ++cs.misses;
    MemRequest down{r.line, false, false, r.client, r.sub, this, r.line, r.format};
    const Tick ready = below->request(down, hit_at);
    if (ready != kNeverTick) ctx_.events->at(ready, this, r.line);
    return kNeverTick;
}

void CacheModule::write_back(uint64_t line, Client c, Tick at) {
    st_.client[size_t(c)].writeback_bytes += p_.geometry.line_bytes;
    MemRequest w{line, true, true, c, 0xff, nullptr, 0};
    below->request(w, at);
}

void CacheModule::mem_response(uint64_t line, Tick at) {
    std::vector<Waiter> waiters;
    waiters.swap(spare_);  // a list with storage (a nested call would find none and allocate)
    mshrs_.complete(line, waiters);
    bool dirty = false;
    Client owner = p_.owner;
    for (const Waiter& w : waiters) dirty |= w.r.write;
    if (!waiters.empty()) owner = waiters.front().r.client;
    st_.client[size_t(owner)].fill_bytes += p_.geometry.line_bytes;
    if (!waiters.empty() && st_.texture_mode_fill_bytes[0].declared() && owner == Client::Texture &&
        waiters.front().r.sub < 4)
        st_.texture_mode_fill_bytes[waiters.front().r.sub] += p_.geometry.line_bytes;
    if (!waiters.empty() && st_.texture_mode_fill_bytes[0].declared() && owner == Client::Texture)
        if (auto* fs = ctx_.texture_format(waiters.front().r.format))
            fs->l2_bytes += p_.geometry.line_bytes;
    const mem::Cache::Victim v = cache_.fill(line, dirty, uint8_t(owner));
    if (v.valid && v.dirty) write_back(v.line, Client(v.owner), at);
    const Tick ready = at + clk_.period;
    for (const Waiter& w : waiters)
        if (w.r.sink) ctx_.events->at(ready, w.r.sink, w.r.tag);
    // Requests that found every MSHR busy try again now.
    if (!blocked_.empty() && at > blocked_since_) {
        st_.time.stall(CacheStall::MshrFull) += clk_.cycle_of(at - blocked_since_);
        blocked_since_ = at;
    }
    while (!blocked_.empty() && !mshrs_.full()) {
        Waiter w = blocked_.front();
        blocked_.pop_front();
        CacheClientStats& cs = st_.client[size_t(w.r.client)];
        --cs.misses;  // counted again by process()
        --cs.lookups;
        cs.bytes -= p_.geometry.line_bytes;
        process(w.r, std::max(at, w.at), true);
    }
    waiters.clear();
    spare_.swap(waiters);
}

void CacheModule::clean(Tick at) {
    cache_.clean([&](uint64_t line, uint8_t owner) { write_back(line, Client(owner), at); });
}

}  // namespace gpusim::gpu
