#include "gpu/memory/detailed_dram.hpp"

#include "common/error.hpp"

namespace gpusim::gpu {

DetailedDram::DetailedDram(sc_core::sc_module_name name, Context& ctx, const dram::Params& p)
    : sc_module(name), ctx_(ctx), p_(p) {
    for (uint32_t c = 0; c < p.org.channels; ++c) ctl_.emplace_back(p, c);
    waiting_.resize(p.org.channels);
    due_.assign(p.org.channels, 0);
    SC_HAS_PROCESS(DetailedDram);
    SC_METHOD(tick);
    sensitive << wake_;
    dont_initialize();
}

uint64_t DetailedDram::access(uint64_t address, uint32_t bursts, bool write, uint64_t arrival,
                              MemSink* sink, uint64_t tag) {
    uint32_t slot;
    if (!free_lines_.empty()) {
        slot = free_lines_.back();
        free_lines_.pop_back();
    } else {
        slot = uint32_t(lines_.size());
        lines_.emplace_back();
    }
    lines_[slot] = Line{sink, tag, bursts, 0, write};
    pending_.push({arrival, seq_++, address, slot, bursts, write});
    schedule(arrival);
    return kPending;
}

void DetailedDram::schedule(uint64_t cycle) {
    const Tick t = std::max(ctx_.mem.tick_of(cycle), now_tick());
    if (wake_at_ != kNeverTick && wake_at_ <= t && wake_at_ >= now_tick()) return;
    wake_at_ = t;
    wake_.notify(to_time(t - now_tick()));
}

void DetailedDram::finish_burst(uint32_t slot, uint64_t done_cycle) {
    Line& l = lines_[slot];
    l.done = std::max(l.done, done_cycle);
    if (--l.left) return;
    if (!l.write && l.sink) ctx_.events->at(ctx_.mem.tick_of(l.done), l.sink, l.tag);
    free_lines_.push_back(slot);
}

void DetailedDram::tick() {
    ctx_.guard([&] {
        wake_at_ = kNeverTick;
        const uint64_t now = ctx_.mem.cycle_at_or_after(now_tick());
        if (now > last_cycle_ + 1)
            for (auto& c : ctl_) c.skip_idle(now);
        last_cycle_ = now;
        while (!pending_.empty() && pending_.top().arrival <= now) {
            Pending p = pending_.top();
            pending_.pop();
            for (uint32_t b = 0; b < p.bursts; ++b, p.address += p_.org.burst_bytes())
                waiting_[dram::decode(p_.org, p.address).channel].push_back(p);
        }
        for (uint32_t c = 0; c < ctl_.size(); ++c) {
            auto& w = waiting_[c];
            bool changed = false;
            while (!w.empty() && ctl_[c].can_accept(w.front().write)) {
                const Pending& p = w.front();
                ctl_[c].enqueue({p.address, p.write, p.line, now});
                if (now > p.arrival) queue_full_cycles_ += now - p.arrival;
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
            if (!d.write) ++read_bursts_done_;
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

void DetailedDram::add_counts(DramCounts& c) const {
    for (uint32_t ch = 0; ch < ctl_.size(); ++ch) {
        const dram::Stats& s = ctl_[ch].stats();
        c.channel_busy[ch] += ctl_[ch].channel().data_busy_cycles();
        c.channel_refresh_stall[ch] += s.refresh_stall_cycles;
        c.channel_bytes[ch] += s.read_bytes + s.write_bytes;
        c.row_hits += s.row_hits;
        c.row_misses += s.row_misses;
        c.row_conflicts += s.row_conflicts;
        c.acts += s.acts;
        c.refreshes += s.refreshes;
        c.reads += s.reads;
        c.writes += s.writes;
        c.forwarded_reads += s.forwarded_reads;
        c.read_latency_sum += s.read_latency_sum;
    }
    c.read_latency_count += read_bursts_done_;
    c.queue_full_cycles += queue_full_cycles_;
}

}  // namespace gpusim::gpu
