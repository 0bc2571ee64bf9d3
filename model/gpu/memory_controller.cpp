#include "gpu/memory_controller.hpp"

#include "common/error.hpp"

namespace gpusim::gpu {

MemoryController::MemoryController(sc_core::sc_module_name name, Context& ctx,
                                   const dram::Params& p, bool detailed, uint32_t line_bytes)
    : sc_module(name), ctx_(ctx), p_(p), detailed_(detailed), line_bytes_(line_bytes), approx_(p) {
    const uint32_t burst = p.org.burst_bytes();
    if (line_bytes % burst && burst % line_bytes)
        fail(
            "config: the cache line ({} bytes) and the DRAM burst ({} bytes) must divide one "
            "another",
            line_bytes, burst);
    bursts_per_line_ = std::max<uint32_t>(1, line_bytes / burst);
    for (uint32_t c = 0; c < p.org.channels; ++c) ctl_.emplace_back(p, c);
    waiting_.resize(p.org.channels);
    due_.assign(p.org.channels, 0);
    const std::string n = basename();
    auto& s = ctx.stats;
    for (uint32_t c = 0; c < p.org.channels; ++c) {
        channel_blocks_.push_back(&ctx.block(fmt::format("{}.ch{}", n, c), ctx.mem,
                                             "the channel's data bus was transferring",
                                             {"refresh"}));
        channel_bytes_.push_back(&s.add(fmt::format("{}.ch{}.bytes", n, c), "bytes",
                                        "bytes its bursts moved (reads and writes)"));
    }
    for (size_t c = 0; c < kClients; ++c) {
        const std::string k = n + "." + gcs::client_name(Client(c));
        read_bytes_[c] = &s.add(k + ".read_bytes", "bytes", "bytes read from DRAM");
        write_bytes_[c] = &s.add(k + ".write_bytes", "bytes", "bytes written to DRAM");
    }
    static const char* modes[] = {"nearest", "bilinear", "trilinear", "anisotropic"};
    for (size_t m = 0; m < 4; ++m)
        tex_mode_bytes_[m] = &s.add(fmt::format("{}.texture.{}.read_bytes", n, modes[m]), "bytes",
                                    "bytes read from DRAM for texture lookups filtered this way");
    row_hits_ = &s.add(n + ".row_hits", "bursts", "column accesses to an open row");
    row_misses_ =
        &s.add(n + ".row_misses", "bursts", "accesses that needed an ACT of a closed bank");
    row_conflicts_ = &s.add(n + ".row_conflicts", "bursts",
                            "accesses that needed a PRE of another row, then an ACT");
    acts_ = &s.add(n + ".activates", "commands", "ACT commands");
    refreshes_ =
        &s.add(n + ".refreshes", "commands", "all-bank refreshes (those in idle time included)");
    reads_ = &s.add(n + ".reads", "bursts", "read bursts");
    writes_ = &s.add(n + ".writes", "bursts", "write bursts");
    forwarded_ = &s.add(n + ".forwarded_reads", "bursts", "reads answered from the write queue");
    latency_sum_ = &s.add(n + ".read_latency_sum", "memory cycles",
                          "sum over read bursts of arrival to last data");
    latency_count_ = &s.add(n + ".read_latency_count", "bursts", "read bursts in read_latency_sum");
    queue_full_ = &s.add(n + ".queue_full_cycles", "memory cycles",
                         "cycles a burst waited because its channel's queue was full");
    SC_HAS_PROCESS(MemoryController);
    SC_METHOD(tick);
    sensitive << wake_;
    dont_initialize();
}

Tick MemoryController::request(const MemRequest& r, Tick at) {
    const Clock& mc = ctx_.mem;
    const uint64_t arrival = mc.cycle_at_or_after(at);
    const uint32_t burst = p_.org.burst_bytes();
    const uint64_t base = r.line * line_bytes_;
    (r.write ? write_bytes_ : read_bytes_)[size_t(r.client)][0] += line_bytes_;
    if (!r.write && r.client == Client::Texture && r.sub < 4)
        *tex_mode_bytes_[r.sub] += line_bytes_;
    if (!detailed_) {
        // Reservations, no scheduling: see dram::Approximate.
        uint64_t done = arrival;
        for (uint32_t b = 0; b < bursts_per_line_; ++b)
            done = std::max(done, approx_.access(base + uint64_t(b) * burst, r.write, arrival));
        if (!r.write) *latency_count_ += bursts_per_line_;
        return r.write ? at : mc.tick_of(done);
    }
    uint32_t slot;
    if (!free_lines_.empty()) {
        slot = free_lines_.back();
        free_lines_.pop_back();
    } else {
        slot = uint32_t(lines_.size());
        lines_.emplace_back();
    }
    lines_[slot] = Line{r.sink, r.tag, bursts_per_line_, 0, r.write};
    pending_.push({arrival, seq_++, base, slot, r.write});
    schedule(arrival);
    return r.write ? at : kNeverTick;
}

void MemoryController::schedule(uint64_t cycle) {
    const Tick t = std::max(ctx_.mem.tick_of(cycle), now_tick());
    if (wake_at_ != kNeverTick && wake_at_ <= t && wake_at_ >= now_tick()) return;
    wake_at_ = t;
    wake_.notify(to_time(t - now_tick()));
}

void MemoryController::finish_burst(uint32_t slot, uint64_t done_cycle) {
    Line& l = lines_[slot];
    l.done = std::max(l.done, done_cycle);
    if (--l.left) return;
    if (!l.write && l.sink) ctx_.events->at(ctx_.mem.tick_of(l.done), l.sink, l.tag);
    free_lines_.push_back(slot);
}

void MemoryController::tick() {
    ctx_.guard([&] {
        wake_at_ = kNeverTick;
        const uint64_t now = ctx_.mem.cycle_at_or_after(now_tick());
        if (now > last_cycle_ + 1)
            for (auto& c : ctl_) c.skip_idle(now);
        last_cycle_ = now;
        while (!pending_.empty() && pending_.top().arrival <= now) {
            Pending p = pending_.top();
            pending_.pop();
            for (uint32_t b = 0; b < bursts_per_line_; ++b, p.address += p_.org.burst_bytes())
                waiting_[dram::decode(p_.org, p.address).channel].push_back(p);
        }
        for (uint32_t c = 0; c < ctl_.size(); ++c) {
            auto& w = waiting_[c];
            bool changed = false;
            while (!w.empty() && ctl_[c].can_accept(w.front().write)) {
                const Pending& p = w.front();
                ctl_[c].enqueue({p.address, p.write, p.line, now});
                if (now > p.arrival) *queue_full_ += now - p.arrival;
                w.pop_front();
                changed = true;
            }
            if (ctl_[c].idle()) {
                ctl_[c].skip_idle(now);
                due_[c] = UINT64_MAX;
            } else if (changed || now >= due_[c]) {
                // Nothing changed since next_event() said `due_`: no step before it could issue.
                ctl_[c].step(now, done_);
                due_[c] = ctl_[c].next_event(now);
            }
        }
        for (const auto& d : done_) {
            if (!d.write) {
                *latency_count_ += 1;
            }
            finish_burst(uint32_t(d.id), d.done);
        }
        done_.clear();
        uint64_t next = UINT64_MAX;
        bool busy = false;
        for (uint32_t c = 0; c < ctl_.size(); ++c) {
            if (ctl_[c].idle() && waiting_[c].empty()) continue;
            busy = true;
            next = std::min(next, due_[c]);
            if (!waiting_[c].empty()) next = std::min(next, now + 1);
        }
        if (!pending_.empty()) next = std::min(next, pending_.top().arrival);
        if (next != UINT64_MAX)
            schedule(std::max(next, now + 1));
        else if (busy)
            fail("memory controller: no progress at memory cycle {}", now);
    });
}

size_t MemoryController::queued(uint32_t c) const {
    return detailed_ ? ctl_[c].queued() + waiting_[c].size() : 0;
}

void MemoryController::sync_stats() {
    // Both models' counts: a run may switch between them draw by draw.
    const dram::Stats& a = approx_.stats();
    dram::Stats t;
    for (uint32_t c = 0; c < ctl_.size(); ++c) {
        const dram::Stats& s = ctl_[c].stats();
        *channel_blocks_[c]->busy =
            ctl_[c].channel().data_busy_cycles() + approx_.data_busy_cycles(c);
        channel_blocks_[c]->stall("refresh") =
            s.refresh_stall_cycles + approx_.refresh_stall_cycles(c);
        *channel_bytes_[c] = s.read_bytes + s.write_bytes + approx_.bytes(c);
        t.row_hits += s.row_hits;
        t.row_misses += s.row_misses;
        t.row_conflicts += s.row_conflicts;
        t.acts += s.acts;
        t.refreshes += s.refreshes;
        t.reads += s.reads;
        t.writes += s.writes;
        t.forwarded_reads += s.forwarded_reads;
        t.read_latency_sum += s.read_latency_sum;
    }
    *row_hits_ = t.row_hits + a.row_hits;
    *row_misses_ = t.row_misses + a.row_misses;
    *row_conflicts_ = t.row_conflicts + a.row_conflicts;
    *acts_ = t.acts + a.acts;
    *refreshes_ = t.refreshes + a.refreshes;
    *reads_ = t.reads + a.reads;
    *writes_ = t.writes + a.writes;
    *forwarded_ = t.forwarded_reads;
    *latency_sum_ = t.read_latency_sum + a.read_latency_sum;
}

}  // namespace gpusim::gpu
