#include "dram/dram.hpp"

#include <algorithm>
#include <bit>
#include <cctype>
#include <fstream>
#include <limits>
#include <sstream>

#include "common/error.hpp"

namespace gpusim::dram {

namespace {

constexpr uint64_t kNever = std::numeric_limits<uint64_t>::max();

uint32_t log2u(uint64_t v) {
    return v ? uint32_t(std::bit_width(v) - 1) : 0;
}

}  // namespace

const char* cmd_name(Cmd c) {
    static const char* names[] = {"ACT", "PRE", "PREA", "RD", "WR", "RDA", "WRA", "REF"};
    return names[size_t(c)];
}

Address decode(const Organization& o, uint64_t address) {
    Address a;
    uint64_t v = address >> log2u(o.burst_bytes());
    for (auto it = o.mapping.rbegin(); it != o.mapping.rend(); ++it) {
        uint32_t* dst = nullptr;
        uint64_t count = 1;
        switch (*it) {
            case Field::Row:
                dst = &a.row, count = o.rows;
                break;
            case Field::Rank:
                dst = &a.rank, count = o.ranks;
                break;
            case Field::BankGroup:
                dst = &a.bank_group, count = o.bank_groups;
                break;
            case Field::Bank:
                dst = &a.bank, count = o.banks_per_group;
                break;
            case Field::Channel:
                dst = &a.channel, count = o.channels;
                break;
            case Field::Column:
                dst = &a.column, count = o.columns / o.burst_length;
                break;
        }
        *dst = uint32_t(v & (count - 1));
        v >>= log2u(count);
    }
    a.column *= o.burst_length;
    return a;
}

// --- Channel ----------------------------------------------------------------

Channel::Channel(const Params& p)
    : o_(p.org), t_(p.t), banks_(size_t(p.org.ranks) * p.org.banks()), ranks_(p.org.ranks) {}

bool Channel::all_closed(uint32_t rank) const {
    for (uint32_t g = 0; g < o_.bank_groups; ++g)
        for (uint32_t b = 0; b < o_.banks_per_group; ++b)
            if (banks_[index(rank, g, b)].open) return false;
    return true;
}

void Channel::close_all(uint32_t rank) {
    for (uint32_t g = 0; g < o_.bank_groups; ++g)
        for (uint32_t b = 0; b < o_.banks_per_group; ++b) banks_[index(rank, g, b)].open = false;
}

bool Channel::state_ok(Cmd c, const Address& a) const {
    switch (c) {
        case Cmd::ACT:
            return !bank(a).open;
        case Cmd::PRE:
            return bank(a).open;
        case Cmd::PREA:
            return true;
        case Cmd::RD:
        case Cmd::WR:
        case Cmd::RDA:
        case Cmd::WRA:
            return bank(a).open && bank(a).row == a.row;
        case Cmd::REF:
            return all_closed(a.rank);
        default:
            return false;
    }
}

uint64_t Channel::earliest(Cmd c, const Address& a) const {
    const Bank& b = bank(a);
    switch (c) {
        case Cmd::ACT: {
            uint64_t e = b.next[kAct];
            const Rank& r = ranks_[a.rank];
            if (r.acts.size() == 4) e = std::max(e, r.acts.front() + t_.faw);
            return e;
        }
        case Cmd::PRE:
            return b.next[kPre];
        case Cmd::PREA: {
            uint64_t e = 0;
            for (uint32_t g = 0; g < o_.bank_groups; ++g)
                for (uint32_t k = 0; k < o_.banks_per_group; ++k) {
                    const Bank& x = banks_[index(a.rank, g, k)];
                    if (x.open) e = std::max(e, x.next[kPre]);
                }
            return e;
        }
        case Cmd::RD:
        case Cmd::RDA:
            return b.next[kRd];
        case Cmd::WR:
        case Cmd::WRA:
            return b.next[kWr];
        case Cmd::REF: {
            uint64_t e = ranks_[a.rank].next_ref;
            for (uint32_t g = 0; g < o_.bank_groups; ++g)
                for (uint32_t k = 0; k < o_.banks_per_group; ++k)
                    e = std::max(e, banks_[index(a.rank, g, k)].next[kAct]);
            return e;
        }
        default:
            return kNever;
    }
}

void Channel::precharge_at(Bank& b, uint64_t when) {
    b.open = false;
    bump(b.next[kAct], when + t_.rp);
}

void Channel::issue(Cmd c, const Address& a, uint64_t t) {
    if (!allowed(c, a, t))
        fail(
            "DRAM model: {} to rank {} group {} bank {} at cycle {} breaks a timing rule or the "
            "bank state (earliest {})",
            cmd_name(c), a.rank, a.bank_group, a.bank, t, earliest(c, a));
    Bank& b = bank(a);
    const uint64_t burst = t_.burst;
    auto each_bank = [&](auto&& fn) {
        for (uint32_t r = 0; r < o_.ranks; ++r)
            for (uint32_t g = 0; g < o_.bank_groups; ++g)
                for (uint32_t k = 0; k < o_.banks_per_group; ++k) fn(banks_[index(r, g, k)], r, g);
    };
    switch (c) {
        case Cmd::ACT: {
            each_bank([&](Bank& x, uint32_t r, uint32_t g) {
                if (r != a.rank) return;
                bump(x.next[kAct], t + (g == a.bank_group ? t_.rrd_l : t_.rrd_s));
            });
            b.open = true;
            b.row = a.row;
            b.act_at = t;
            bump(b.next[kRd], t + t_.rcd);
            bump(b.next[kWr], t + t_.rcd);
            bump(b.next[kPre], t + t_.ras);
            bump(b.next[kAct], t + t_.rc);
            Rank& rk = ranks_[a.rank];
            rk.acts.push_back(t);
            if (rk.acts.size() > 4) rk.acts.pop_front();
            break;
        }
        case Cmd::PRE:
            precharge_at(b, t);
            break;
        case Cmd::PREA:
            each_bank([&](Bank& x, uint32_t r, uint32_t) {
                if (r == a.rank && x.open) precharge_at(x, t);
            });
            break;
        case Cmd::RD:
        case Cmd::RDA: {
            const uint64_t rtw =
                uint64_t(t_.cl) + burst + 2 > t_.cwl ? t_.cl + burst + 2 - t_.cwl : 0;
            const uint64_t rtw_rank =
                uint64_t(t_.cl) + burst + t_.rtrs > t_.cwl ? t_.cl + burst + t_.rtrs - t_.cwl : 0;
            each_bank([&](Bank& x, uint32_t r, uint32_t g) {
                if (r == a.rank) {
                    bump(x.next[kRd], t + (g == a.bank_group ? t_.ccd_l : t_.ccd_s));
                    bump(x.next[kWr], t + rtw);
                } else {
                    bump(x.next[kRd], t + burst + t_.rtrs);
                    bump(x.next[kWr], t + rtw_rank);
                }
            });
            bump(b.next[kPre], t + t_.rtp);
            data_busy_ += burst;
            if (c == Cmd::RDA) precharge_at(b, std::max(t + t_.rtp, b.act_at + t_.ras));
            break;
        }
        case Cmd::WR:
        case Cmd::WRA: {
            const uint64_t wtr_rank =
                uint64_t(t_.cwl) + burst + t_.rtrs > t_.cl ? t_.cwl + burst + t_.rtrs - t_.cl : 0;
            each_bank([&](Bank& x, uint32_t r, uint32_t g) {
                if (r == a.rank) {
                    const bool same = g == a.bank_group;
                    bump(x.next[kWr], t + (same ? t_.ccd_l : t_.ccd_s));
                    bump(x.next[kRd], t + t_.cwl + burst + (same ? t_.wtr_l : t_.wtr_s));
                } else {
                    bump(x.next[kWr], t + burst + t_.rtrs);
                    bump(x.next[kRd], t + wtr_rank);
                }
            });
            bump(b.next[kPre], t + t_.cwl + burst + t_.wr);
            data_busy_ += burst;
            if (c == Cmd::WRA) precharge_at(b, t + t_.cwl + burst + t_.wr);
            break;
        }
        case Cmd::REF:
            each_bank([&](Bank& x, uint32_t r, uint32_t) {
                if (r == a.rank) bump(x.next[kAct], t + t_.rfc);
            });
            ranks_[a.rank].next_ref = t + t_.rfc;
            break;
        default:
            break;
    }
}

// --- Controller -------------------------------------------------------------

void Stats::add(const Stats& o) {
    reads += o.reads;
    writes += o.writes;
    read_bytes += o.read_bytes;
    write_bytes += o.write_bytes;
    row_hits += o.row_hits;
    row_misses += o.row_misses;
    row_conflicts += o.row_conflicts;
    forwarded_reads += o.forwarded_reads;
    acts += o.acts;
    pres += o.pres;
    refreshes += o.refreshes;
    refresh_stall_cycles += o.refresh_stall_cycles;
    data_busy_cycles += o.data_busy_cycles;
    read_latency_sum += o.read_latency_sum;
    read_latencies.insert(read_latencies.end(), o.read_latencies.begin(), o.read_latencies.end());
}

void Controller::Queue::push(Entry e) {
    const uint32_t b = e.bank;
    if (bank[b].empty()) {
        slot[b] = uint32_t(busy.size());
        busy.push_back(b);
    }
    bank[b].push_back(std::move(e));
    ++size;
}

void Controller::Queue::erase(uint32_t b, size_t i) {
    std::vector<Entry>& l = bank[b];
    l.erase(l.begin() + long(i));
    --size;
    if (!l.empty()) return;
    // The last bank of `busy` takes the emptied one's place.
    const uint32_t last = busy.back();
    busy[slot[b]] = last;
    slot[last] = slot[b];
    busy.pop_back();
    slot[b] = UINT32_MAX;
}

Controller::Controller(const Params& p, uint32_t channel)
    : p_(p),
      index_(channel),
      ch_(p),
      refresh_due_(p.org.ranks),
      refresh_start_(p.org.ranks, kNever) {
    const size_t banks = size_t(p.org.ranks) * p.org.banks();
    for (Queue* q : {&reads_, &writes_}) {
        q->writes = q == &writes_;
        q->bank.resize(banks);
        q->want.assign(banks, 0);
        q->slot.assign(banks, UINT32_MAX);
    }
    // Ranks refresh staggered across the interval so they do not all stall at once.
    for (uint32_t r = 0; r < p.org.ranks; ++r) refresh_due_[r] = p.t.refi / p.org.ranks * (r + 1);
}

bool Controller::blocked(uint32_t rank) const {
    return p_.org.refresh && refresh_start_[rank] != kNever;
}

void Controller::skip_idle(uint64_t now) {
    if (!p_.org.refresh || !idle()) return;
    for (uint32_t r = 0; r < p_.org.ranks; ++r) {
        if (refresh_start_[r] != kNever || refresh_due_[r] > now) continue;
        while (refresh_due_[r] <= now) {
            refresh_due_[r] += p_.t.refi;
            ++stats_.refreshes;
        }
        ch_.close_all(r);
        Address x;
        x.rank = r;
        for (x.bank_group = 0; x.bank_group < p_.org.bank_groups; ++x.bank_group)
            for (x.bank = 0; x.bank < p_.org.banks_per_group; ++x.bank) forget(x);
    }
}

bool Controller::can_accept(bool write) const {
    return (write ? writes_.size : reads_.size) < p_.org.queue_entries;
}

void Controller::enqueue(const Request& r) {
    Entry e{r, decode(p_.org, r.address)};
    e.bank = uint32_t(bank_index(e.a));
    e.seq = seq_++;
    if (e.a.channel != index_)
        fail("DRAM model: request 0x{:x} maps to channel {}, not {}", r.address, e.a.channel,
             index_);
    if (!r.write) {
        // A write to the same burst is in the same bank's write queue.
        const uint64_t burst_mask = ~uint64_t(p_.org.burst_bytes() - 1);
        for (const Entry& w : writes_.bank[e.bank])
            if ((w.r.address & burst_mask) == (r.address & burst_mask)) {
                // The newest data is in the write queue: answered without DRAM.
                ++stats_.forwarded_reads;
                forwarded_.push_back({r.id, false, r.arrival + 1});
                return;
            }
    }
    Queue& q = r.write ? writes_ : reads_;
    if (ch_.open_at(e.bank) && ch_.row_at(e.bank) == e.a.row) ++q.want[e.bank];
    q.push(std::move(e));
    if (r.write) update_drain();
}

void Controller::update_drain() {
    // Hysteresis on the write queue's length, decided whenever it changes.
    if (writes_.size >= p_.org.write_high)
        drain_ = true;
    else if (writes_.size <= p_.org.write_low)
        drain_ = false;
}

bool Controller::draining(size_t reads, size_t writes) const {
    if (writes == 0) return false;
    if (reads == 0) return true;
    return drain_;
}

Cmd Controller::column_cmd(const Entry& e) const {
    if (p_.org.open_page) return e.r.write ? Cmd::WR : Cmd::RD;
    return e.r.write ? Cmd::WRA : Cmd::RDA;
}

void Controller::recount(const Address& a) {
    const size_t b = bank_index(a);
    const uint32_t row = ch_.open_row(a);
    for (Queue* q : {&reads_, &writes_}) {
        uint16_t n = 0;
        for (const Entry& e : q->bank[b]) n += e.a.row == row;
        q->want[b] = n;
    }
}

void Controller::forget(const Address& a) {
    reads_.want[bank_index(a)] = 0;
    writes_.want[bank_index(a)] = 0;
}

// Issues a command and keeps the open-row counts in step.
void Controller::issue(Cmd c, const Address& a, uint64_t t) {
    ch_.issue(c, a, t);
    switch (c) {
        case Cmd::ACT:
            recount(a);
            break;
        case Cmd::PRE:
        case Cmd::RDA:
        case Cmd::WRA:
            forget(a);
            break;
        case Cmd::PREA: {
            Address x = a;
            for (x.bank_group = 0; x.bank_group < p_.org.bank_groups; ++x.bank_group)
                for (x.bank = 0; x.bank < p_.org.banks_per_group; ++x.bank) forget(x);
            break;
        }
        default:
            break;
    }
}

bool Controller::try_refresh(uint64_t now) {
    if (!p_.org.refresh) return false;
    for (uint32_t r = 0; r < p_.org.ranks; ++r) {
        if (now < refresh_due_[r]) continue;
        if (refresh_start_[r] == kNever) refresh_start_[r] = now;
        Address a;
        a.channel = index_;
        a.rank = r;
        if (ch_.all_closed(r)) {
            if (ch_.allowed(Cmd::REF, a, now)) {
                issue(Cmd::REF, a, now);
                ++stats_.refreshes;
                bool waiting = false;
                for (const Queue* q : {&reads_, &writes_})
                    for (uint32_t b : q->busy) waiting |= q->bank[b].front().a.rank == r;
                if (waiting) stats_.refresh_stall_cycles += now + p_.t.rfc - refresh_start_[r];
                refresh_due_[r] += p_.t.refi;
                refresh_start_[r] = kNever;
                return true;
            }
            continue;
        }
        for (a.bank_group = 0; a.bank_group < p_.org.bank_groups; ++a.bank_group)
            for (a.bank = 0; a.bank < p_.org.banks_per_group; ++a.bank)
                if (ch_.open(a) && ch_.allowed(Cmd::PRE, a, now)) {
                    issue(Cmd::PRE, a, now);
                    ++stats_.pres;
                    return true;
                }
    }
    return false;
}

bool Controller::try_queue(Queue& q, uint64_t now, std::vector<Completion>& done) {
    // First ready: the oldest request whose column command can go now (its
    // bank open at its row, and the bank's column timing met).
    uint32_t best_bank = 0;
    size_t best_i = 0;
    uint64_t best = kNever;
    for (uint32_t b : q.busy) {
        if (!q.want[b] || now < ch_.column_ready(b, q.writes)) continue;
        const std::vector<Entry>& l = q.bank[b];
        if (blocked(l.front().a.rank)) continue;
        const uint32_t row = ch_.row_at(b);
        for (size_t i = 0; i < l.size(); ++i)
            if (l[i].a.row == row) {
                if (l[i].seq < best) best = l[i].seq, best_bank = b, best_i = i;
                break;
            }
    }
    if (best != kNever) {
        Entry e = std::move(q.bank[best_bank][best_i]);
        q.erase(best_bank, best_i);
        if (q.writes) update_drain();
        const Cmd c = column_cmd(e);
        issue(c, e.a, now);
        if (c == Cmd::RD || c == Cmd::WR) --q.want[e.bank];
        if (e.precharged)
            ++stats_.row_conflicts;
        else if (e.activated)
            ++stats_.row_misses;
        else
            ++stats_.row_hits;
        const uint64_t end = now + (e.r.write ? p_.t.cwl : p_.t.cl) + p_.t.burst;
        if (e.r.write) {
            ++stats_.writes;
            stats_.write_bytes += p_.org.burst_bytes();
        } else {
            ++stats_.reads;
            stats_.read_bytes += p_.org.burst_bytes();
            const uint64_t lat = end - e.r.arrival;
            stats_.read_latency_sum += lat;
            stats_.read_latencies.push_back(uint32_t(std::min<uint64_t>(lat, UINT32_MAX)));
        }
        done.push_back({e.r.id, e.r.write, end});
        return true;
    }
    // Then first come, first served: the oldest request's row command. Only
    // a bank's oldest request can be it: a closed bank's requests all want
    // an ACT, and an open bank is precharged only when none of its queued
    // requests wants the open row (then none of them is to that row).
    Cmd cmd = Cmd::Count;
    for (uint32_t b : q.busy) {
        const Entry& e = q.bank[b].front();
        if (e.seq >= best || blocked(e.a.rank)) continue;
        if (!ch_.open_at(b)) {
            if (now >= ch_.act_ready(b, e.a.rank)) best = e.seq, best_bank = b, cmd = Cmd::ACT;
        } else if (!q.want[b] && now >= ch_.pre_ready(b)) {
            best = e.seq, best_bank = b, cmd = Cmd::PRE;
        }
    }
    if (cmd == Cmd::Count) return false;
    Entry& e = q.bank[best_bank].front();
    issue(cmd, e.a, now);
    if (cmd == Cmd::ACT) {
        ++stats_.acts;
        e.activated = true;
    } else {
        ++stats_.pres;
        e.precharged = true;
    }
    return true;
}

bool Controller::step(uint64_t now, std::vector<Completion>& done) {
    for (size_t i = 0; i < forwarded_.size();) {
        if (forwarded_[i].done <= now) {
            done.push_back(forwarded_[i]);
            forwarded_.erase(forwarded_.begin() + long(i));
        } else {
            ++i;
        }
    }
    if (issued_at_ == now) return false;
    if (try_refresh(now)) {
        issued_at_ = now;
        return true;
    }
    Queue& q = draining(reads_.size, writes_.size) ? writes_ : reads_;
    if (q.size == 0 || !try_queue(q, now, done)) return false;
    issued_at_ = now;
    return true;
}

uint64_t Controller::next_event(uint64_t now) const {
    uint64_t t = kNever;
    for (const Completion& f : forwarded_) t = std::min(t, f.done);
    if (p_.org.refresh) {
        for (uint32_t r = 0; r < p_.org.ranks; ++r) {
            if (refresh_start_[r] == kNever && now < refresh_due_[r]) {
                t = std::min(t, refresh_due_[r]);
                continue;
            }
            Address a;
            a.channel = index_;
            a.rank = r;
            if (ch_.all_closed(r)) {
                t = std::min(t, ch_.earliest(Cmd::REF, a));
                continue;
            }
            for (a.bank_group = 0; a.bank_group < p_.org.bank_groups; ++a.bank_group)
                for (a.bank = 0; a.bank < p_.org.banks_per_group; ++a.bank)
                    if (ch_.open(a)) t = std::min(t, ch_.earliest(Cmd::PRE, a));
        }
    }
    const Queue& q = draining(reads_.size, writes_.size) ? writes_ : reads_;
    // Per bank, the earliest command any of its requests could take: an ACT
    // of a closed bank, a column command to the open row, or else a PRE
    // (none while a request wants the open row).
    for (uint32_t b : q.busy) {
        const uint32_t rank = q.bank[b].front().a.rank;
        if (blocked(rank)) continue;
        if (!ch_.open_at(b))
            t = std::min(t, ch_.act_ready(b, rank));
        else if (q.want[b])
            t = std::min(t, ch_.column_ready(b, q.writes));
        else
            t = std::min(t, ch_.pre_ready(b));
    }
    if (t == kNever) return kNever;
    return std::max(t, now + 1);
}

// --- Approximate -------------------------------------------------------------

Approximate::Approximate(const Params& p) : p_(p), ch_(p.org.channels) {
    for (Chan& c : ch_) {
        c.next_refresh = p.t.refi;
        c.banks.resize(size_t(p.org.ranks) * p.org.banks());
    }
}

uint64_t Approximate::after_refresh(Chan& c, uint64_t data, uint64_t cycles) {
    if (!p_.org.refresh) return data;
    // The bus is lost for tRFC every tREFI, and refresh closes the rows.
    while (data + cycles > c.next_refresh) {
        if (data < c.next_refresh + p_.t.rfc) {
            c.ref_stall += c.next_refresh + p_.t.rfc - data;
            data = c.next_refresh + p_.t.rfc;
        }
        ++stats_.refreshes;
        c.next_refresh += p_.t.refi;
        for (Bank& x : c.banks) x.open = false;
    }
    return data;
}

uint64_t Approximate::access(uint64_t address, bool write, uint64_t arrival) {
    const Timing& t = p_.t;
    const Organization& o = p_.org;
    const Address a = decode(o, address);
    Chan& c = ch_[a.channel];
    // The row outcome sets a read's latency.
    Bank& b = c.banks[bank_index(o, a)];
    uint64_t ready = arrival;  // when the column command could go
    if (b.open && b.row == a.row) {
        ++stats_.row_hits;
    } else {
        if (b.open) {
            ++stats_.row_conflicts;
            ++stats_.pres;
            ready += t.rp;
        } else {
            ++stats_.row_misses;
        }
        ++stats_.acts;
        // An ACT comes tRC after the bank's last one and tRRD_S after the
        // channel's, where that ACT lies before this request's arrival.
        // One made later in call order but earlier in time is not waited
        // for: the detailed controller would have reordered the two.
        if (b.last_act <= arrival) ready = std::max(ready, b.last_act + t.rc);
        if (c.last_act <= arrival) ready = std::max(ready, c.last_act + t.rrd_s);
        b.last_act = c.last_act = ready;
        ready += t.rcd;
        b.open = o.open_page;
        b.row = a.row;
    }
    c.bytes += o.burst_bytes();
    if (write) {
        ++stats_.writes;
        stats_.write_bytes += o.burst_bytes();
        // Posted: a write waits in the write queue, and once the queue
        // holds write_high - write_low of them they are drained together,
        // holding the bus for their bursts and a turnaround each way
        // (RD -> WR 2 cycles between the bursts, WR -> RD tWTR_S).
        if (++c.queued_writes >= (o.write_high > o.write_low ? o.write_high - o.write_low : 1)) {
            const uint64_t n = c.queued_writes;
            c.queued_writes = 0;
            const uint64_t start =
                after_refresh(c, std::max(arrival + t.cwl, c.bus_free + 2), n * t.burst);
            c.bus_free = start + n * t.burst + t.wtr_s;
            c.busy += n * t.burst;  // the bus moves writes only when they drain
        }
        return arrival + t.cwl + t.burst;
    }
    const uint64_t data = after_refresh(c, std::max(ready + t.cl, c.bus_free), t.burst);
    c.bus_free = data + t.burst;
    c.busy += t.burst;
    const uint64_t done = data + t.burst;
    ++stats_.reads;
    stats_.read_bytes += o.burst_bytes();
    stats_.read_latency_sum += done - arrival;
    return done;
}

// --- Trace runner -----------------------------------------------------------

std::vector<TraceRequest> parse_trace(const std::string& path) {
    std::ifstream in(path);
    if (!in) fail("{}: cannot open the request trace", path);
    std::vector<TraceRequest> out;
    std::string line;
    size_t no = 0;
    while (std::getline(in, line)) {
        ++no;
        const size_t hash = line.find('#');
        if (hash != std::string::npos) line.resize(hash);
        std::istringstream ls(line);
        std::string addr, op, cyc;
        if (!(ls >> addr)) continue;  // blank
        if (!(ls >> op >> cyc))
            fail("{} line {}: expected '0xADDRESS READ|WRITE CYCLE', got '{}'", path, no, line);
        std::string extra;
        if (ls >> extra) fail("{} line {}: unexpected '{}' after the cycle", path, no, extra);
        TraceRequest r{};
        try {
            size_t used = 0;
            r.address = std::stoull(addr, &used, 0);
            if (used != addr.size()) throw std::invalid_argument(addr);
        } catch (...) {
            fail("{} line {}: '{}' is not an address (expected hexadecimal like 0x1f40)", path, no,
                 addr);
        }
        for (auto& ch : op) ch = char(std::toupper(uint8_t(ch)));
        if (op == "READ" || op == "RD" || op == "R")
            r.write = false;
        else if (op == "WRITE" || op == "WR" || op == "W")
            r.write = true;
        else
            fail("{} line {}: '{}' must be READ or WRITE", path, no, op);
        try {
            size_t used = 0;
            r.cycle = std::stoull(cyc, &used, 10);
            if (used != cyc.size()) throw std::invalid_argument(cyc);
        } catch (...) {
            fail("{} line {}: '{}' is not a cycle number", path, no, cyc);
        }
        out.push_back(r);
    }
    return out;
}

TraceResult run_requests(const Params& p, const std::vector<TraceRequest>& reqs) {
    std::vector<Controller> ctl;
    for (uint32_t c = 0; c < p.org.channels; ++c) ctl.emplace_back(p, c);
    TraceResult res;
    res.requests = reqs.size();
    std::vector<Completion> done;
    size_t next = 0;
    uint64_t now = 0, last_end = 0, outstanding = 0;
    while (next < reqs.size() || outstanding) {
        bool full = false;
        while (next < reqs.size() && reqs[next].cycle <= now) {
            const TraceRequest& r = reqs[next];
            Controller& c = ctl[decode(p.org, r.address).channel];
            if (!c.can_accept(r.write)) {
                full = true;
                break;
            }
            c.enqueue({r.address, r.write, next, now});
            ++outstanding;
            ++next;
        }
        for (Controller& c : ctl) c.step(now, done);
        for (const Completion& d : done) last_end = std::max(last_end, d.done);
        outstanding -= done.size();
        done.clear();
        uint64_t t = kNever;
        for (const Controller& c : ctl)
            if (!c.idle() || next < reqs.size() || outstanding) t = std::min(t, c.next_event(now));
        if (next < reqs.size() && !full) t = std::min(t, std::max(now + 1, reqs[next].cycle));
        if (t == kNever) {
            if (outstanding || next < reqs.size())
                fail("DRAM model: no progress at cycle {} with requests pending", now);
            break;
        }
        if (full) res.queue_full_cycles += t - now;
        now = t;
    }
    for (const Controller& c : ctl) {
        res.stats.add(c.stats());
        res.stats.data_busy_cycles += c.channel().data_busy_cycles();
    }
    res.cycles = last_end;
    return res;
}

TraceResult run_trace(const Params& p, const std::string& path) {
    return run_requests(p, parse_trace(path));
}

}  // namespace gpusim::dram
