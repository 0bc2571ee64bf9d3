#pragma once

// The DRAM model: one channel's bank state machine with every JEDEC timing
// rule, and a memory controller per channel (read and write queues, FR-FCFS
// scheduling, write draining, open or closed pages, all-bank refresh). Plain
// C++, in DRAM command-clock cycles (tCK); the SystemC memory controller and
// `gpusim dram` both drive it.
//
// The rules (JESD79-4 DDR4, JESD209-4 LPDDR4, JESD212 GDDR5, JESD250
// GDDR6 use the same set; a part without bank groups has one group and
// equal _S and _L values):
//   ACT -> RD/WR same bank           tRCD
//   ACT -> PRE same bank             tRAS
//   ACT -> ACT same bank             tRC
//   PRE -> ACT same bank             tRP
//   ACT -> ACT same rank             tRRD_L (same bank group) / tRRD_S
//   four ACTs per rank               within no less than tFAW
//   RD -> RD, WR -> WR same rank     tCCD_L (same bank group) / tCCD_S
//   RD -> WR same rank               CL + BL/n + 2 - CWL (bus turnaround)
//   WR -> RD same rank               CWL + BL/n + tWTR_L (same group) / tWTR_S
//   RD -> PRE                        tRTP
//   WR -> PRE                        CWL + BL/n + tWR
//   column commands of other ranks   BL/n + tRTRS apart on the data bus
//   REF                              all banks precharged, tRP after PRE
//   REF -> ACT                       tRFC; one REF per rank every tREFI
// where BL/n is the burst's length on the bus in tCK (burst length over the
// transfers per clock). Read data arrives CL after RD and lasts BL/n.

#include <algorithm>
#include <array>
#include <cstdint>
#include <deque>
#include <string>
#include <vector>

namespace gpusim::dram {

struct Timing {
    uint32_t cl = 0, cwl = 0, rcd = 0, rp = 0, ras = 0, rc = 0;
    uint32_t rrd_s = 0, rrd_l = 0, ccd_s = 0, ccd_l = 0, faw = 0;
    uint32_t wr = 0, wtr_s = 0, wtr_l = 0, rtp = 0;
    uint32_t refi = 0, rfc = 0, rtrs = 0;
    uint32_t burst = 0;  // data bus cycles per burst (burst length / transfers per clock)
};

enum class Field : uint8_t { Row, Rank, BankGroup, Bank, Channel, Column };

struct Organization {
    uint32_t channels = 1, ranks = 1, bank_groups = 1, banks_per_group = 1;
    uint32_t rows = 1, columns = 1;
    uint32_t bus_bits = 64, burst_length = 8, transfers_per_clock = 2;
    double tck_ps = 1000;
    bool open_page = true;
    bool refresh = true;
    uint32_t queue_entries = 32, write_high = 24, write_low = 8;
    std::vector<Field> mapping;  // most significant first

    uint32_t banks() const { return bank_groups * banks_per_group; }
    uint32_t burst_bytes() const { return bus_bits / 8 * burst_length; }
    // Peak data rate of all channels.
    double peak_gbps() const {
        return double(channels) * bus_bits / 8 * transfers_per_clock / tck_ps * 1000.0;
    }
};

struct Params {
    Organization org;
    Timing t;
};

struct Address {
    uint32_t channel = 0, rank = 0, bank_group = 0, bank = 0, row = 0, column = 0;
};
// Address mapping: the burst offset is the lowest bits, then the fields in
// `mapping` from least to most significant.
Address decode(const Organization& o, uint64_t address);
// A bank's index within its channel: rank, then bank group, then bank.
inline size_t bank_index(const Organization& o, const Address& a) {
    return (size_t(a.rank) * o.bank_groups + a.bank_group) * o.banks_per_group + a.bank;
}

enum class Cmd : uint8_t { ACT, PRE, PREA, RD, WR, RDA, WRA, REF, Count };
const char* cmd_name(Cmd c);

// One channel's banks and the timing state that decides when each command
// may be issued. earliest() is the first cycle a command is legal; issue()
// throws if it is not.
class Channel {
  public:
    explicit Channel(const Params& p);

    uint64_t earliest(Cmd c, const Address& a) const;
    bool allowed(Cmd c, const Address& a, uint64_t t) const {
        return t >= earliest(c, a) && state_ok(c, a);
    }
    void issue(Cmd c, const Address& a, uint64_t t);

    bool open(const Address& a) const { return bank(a).open; }
    uint32_t open_row(const Address& a) const { return bank(a).row; }
    // The same by bank_index() (the controller keeps each request's): the
    // bank's state and the first cycle its column, ACT or PRE command is
    // legal, as earliest() answers them.
    bool open_at(size_t b) const { return banks_[b].open; }
    uint32_t row_at(size_t b) const { return banks_[b].row; }
    uint64_t column_ready(size_t b, bool write) const { return banks_[b].next[write ? kWr : kRd]; }
    uint64_t pre_ready(size_t b) const { return banks_[b].next[kPre]; }
    uint64_t act_ready(size_t b, uint32_t rank) const {
        uint64_t e = banks_[b].next[kAct];
        const Rank& r = ranks_[rank];
        if (r.acts.size() == 4) e = std::max(e, r.acts.front() + t_.faw);
        return e;
    }
    bool all_closed(uint32_t rank) const;
    // An idle refresh closed every bank of the rank at some time before `now`.
    void close_all(uint32_t rank);
    uint64_t data_busy_cycles() const { return data_busy_; }

  private:
    struct Bank {
        bool open = false;
        uint32_t row = 0;
        uint64_t act_at = 0;
        uint64_t next[4] = {0, 0, 0, 0};  // ACT, PRE, RD, WR
    };
    enum { kAct = 0, kPre = 1, kRd = 2, kWr = 3 };
    struct Rank {
        std::deque<uint64_t> acts;  // the last four ACTs, for tFAW
        uint64_t next_ref = 0;
    };
    bool state_ok(Cmd c, const Address& a) const;
    Bank& bank(const Address& a) { return banks_[bank_index(o_, a)]; }
    const Bank& bank(const Address& a) const { return banks_[bank_index(o_, a)]; }
    size_t index(uint32_t r, uint32_t g, uint32_t b) const {
        return bank_index(o_, Address{0, r, g, b, 0, 0});
    }
    void bump(uint64_t& v, uint64_t t) {
        if (t > v) v = t;
    }
    void precharge_at(Bank& b, uint64_t when);

    Organization o_;
    Timing t_;
    std::vector<Bank> banks_;
    std::vector<Rank> ranks_;
    uint64_t data_busy_ = 0;
};

struct Request {
    uint64_t address = 0;
    bool write = false;
    uint64_t id = 0;       // the caller's
    uint64_t arrival = 0;  // cycle it entered the controller
};

struct Completion {
    uint64_t id;
    bool write;
    uint64_t done;  // cycle the data transfer ends
};

struct Stats {
    uint64_t reads = 0, writes = 0, read_bytes = 0, write_bytes = 0;
    uint64_t row_hits = 0, row_misses = 0, row_conflicts = 0;
    uint64_t forwarded_reads = 0;  // answered from the write queue
    uint64_t acts = 0, pres = 0, refreshes = 0;
    uint64_t refresh_stall_cycles = 0;  // cycles queued requests waited on a refreshing rank
    uint64_t data_busy_cycles = 0;
    uint64_t read_latency_sum = 0;
    std::vector<uint32_t> read_latencies;  // cycles, per read
    void add(const Stats& o);
};

// The memory controller of one channel.
class Controller {
  public:
    Controller(const Params& p, uint32_t channel);

    bool can_accept(bool write) const;
    void enqueue(const Request& r);  // r.arrival is the current cycle
    // Issues at most one command at cycle `now` (cycles must not decrease;
    // a second call at a cycle that issued issues nothing: the command bus
    // takes one command per clock); completions are appended to `done`.
    // Returns whether it issued.
    bool step(uint64_t now, std::vector<Completion>& done);
    // The next cycle after `now` at which step() could do something, or
    // UINT64_MAX when idle (refresh included when enabled).
    uint64_t next_event(uint64_t now) const;
    bool idle() const { return reads_.size == 0 && writes_.size == 0 && forwarded_.empty(); }
    // After an idle stretch that ends at `now`: the refreshes that fell due
    // in it were done while nothing waited (counted, no stall), and they
    // left every bank precharged.
    void skip_idle(uint64_t now);
    size_t queued() const { return reads_.size + writes_.size; }

    const Stats& stats() const { return stats_; }
    Stats& stats() { return stats_; }
    const Channel& channel() const { return ch_; }

  private:
    struct Entry {
        Request r;
        Address a;
        uint64_t seq = 0;   // arrival order in the controller (the queue's age)
        uint32_t bank = 0;  // bank_index(a)
        bool precharged = false, activated = false;
    };
    // A read or write queue, kept per bank (each bank's requests oldest
    // first): the scheduler's rules look at a bank's oldest request, or its
    // oldest one to the open row, and take the oldest of those over the
    // banks, which is the request a scan of the whole queue in arrival
    // order finds. `want` counts, per bank, the queued requests to its open
    // row (kept up to date as requests come and go and rows open and close).
    struct Queue {
        bool writes = false;
        std::vector<std::vector<Entry>> bank;
        std::vector<uint16_t> want;
        std::vector<uint32_t> busy;  // banks with a request queued, any order
        std::vector<uint32_t> slot;  // each bank's place in busy (UINT32_MAX: none)
        size_t size = 0;
        void push(Entry e);
        void erase(uint32_t b, size_t i);
    };
    bool try_refresh(uint64_t now);
    bool try_queue(Queue& q, uint64_t now, std::vector<Completion>& done);
    bool blocked(uint32_t rank) const;  // a refresh of the rank is pending
    void recount(const Address& a);     // after an ACT
    void forget(const Address& a);      // after a precharge
    void issue(Cmd c, const Address& a, uint64_t t);
    size_t bank_index(const Address& a) const { return dram::bank_index(p_.org, a); }
    Cmd column_cmd(const Entry& e) const;
    bool draining(size_t reads, size_t writes) const;
    void update_drain();  // after the write queue grows or shrinks

    Params p_;
    uint32_t index_;
    Channel ch_;
    Queue reads_, writes_;
    uint64_t seq_ = 0;
    uint64_t issued_at_ = UINT64_MAX;  // the cycle of the last command
    std::vector<uint64_t> refresh_due_;
    std::vector<uint64_t> refresh_start_;  // when a pending refresh began blocking, or UINT64_MAX
    std::vector<Completion> forwarded_;    // reads answered from the write queue
    bool drain_ = false;
    Stats stats_;
};

// The approximate DRAM: latency by row outcome and one reservation per
// channel, with no queues and no command scheduling. Each bank keeps the
// row it has open, as the requests see it in the order they are made: a
// read to the open row pays CL, one to a closed bank tRCD + CL, one to
// another row tRP + tRCD + CL, and its burst then takes the next free slot
// on the channel's data bus. An ACT waits tRC after its bank's last ACT and
// tRRD_S after its channel's, but only for an ACT that lies before the
// request's arrival: requests come in call order, not time order (a core
// runs ahead of the others by up to a quantum), and waiting for an ACT
// made later in call order but earlier in time charges conflicts that the
// detailed controller's reordering avoids (holding banks in call order
// regardless made the error worse, not better: README "Speed against
// accuracy"). Writes are posted; every write_high - write_low of them are
// drained together, taking the bus for their bursts and a turnaround each
// way (2 cycles RD -> WR, tWTR_S WR -> RD). Refresh takes the bus for tRFC
// every tREFI and closes the rows. What it leaves out: tRAS, tFAW and
// bank-group timing, FR-FCFS reordering and queue limits.
class Approximate {
  public:
    explicit Approximate(const Params& p);
    // The cycle the burst's data transfer ends.
    uint64_t access(uint64_t address, bool write, uint64_t arrival);
    const Stats& stats() const { return stats_; }
    uint64_t data_busy_cycles(uint32_t channel) const { return ch_[channel].busy; }
    uint64_t refresh_stall_cycles(uint32_t channel) const { return ch_[channel].ref_stall; }
    uint64_t bytes(uint32_t channel) const { return ch_[channel].bytes; }  // read and written

  private:
    struct Bank {
        bool open = false;
        uint32_t row = 0;
        uint64_t last_act = UINT64_MAX;  // cycle of its last ACT (none yet: never waited for)
    };
    struct Chan {
        uint64_t bus_free = 0, next_refresh = 0;
        uint32_t queued_writes = 0;      // posted, not yet drained
        uint64_t last_act = UINT64_MAX;  // the channel's last ACT
        uint64_t busy = 0, ref_stall = 0, bytes = 0;
        std::vector<Bank> banks;
    };
    // The first cycle from `data` at which `cycles` of bus time miss the
    // refreshes (each takes the bus for tRFC every tREFI and closes the rows).
    uint64_t after_refresh(Chan& c, uint64_t data, uint64_t cycles);
    Params p_;
    std::vector<Chan> ch_;
    Stats stats_;
};

// Runs a request trace ("0xADDRESS READ|WRITE CYCLE" lines, CYCLE in tCK)
// through the controllers, issuing requests in order.
struct TraceResult {
    Stats stats;
    uint64_t requests = 0;
    uint64_t cycles = 0;  // until the last transfer ends
    uint64_t queue_full_cycles = 0;
};
TraceResult run_trace(const Params& p, const std::string& path);

struct TraceRequest {
    uint64_t address;
    bool write;
    uint64_t cycle;
};
std::vector<TraceRequest> parse_trace(const std::string& path);
TraceResult run_requests(const Params& p, const std::vector<TraceRequest>& reqs);

}  // namespace gpusim::dram
