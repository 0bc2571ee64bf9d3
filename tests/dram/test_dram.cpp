// The DRAM model against the JEDEC timing rules: each rule is checked as
// "not allowed at t-1, allowed at t" on a channel driven by hand, then the
// controller's scheduling, row-buffer accounting, refresh and efficiency on
// hand-made request streams.

#include <gtest/gtest.h>

#include <fstream>

#include "common/error.hpp"
#include "config/gpu_params.hpp"
#include "dram/dram.hpp"

namespace gpusim::dram {
namespace {

// DDR4-3200 from configs/dram/ddr4-3200.yaml: CL 22, CWL 16, tRCD 22,
// tRP 22, tRAS 52, tRC 74, tRRD_S 4, tRRD_L 8, tCCD_S 4, tCCD_L 8,
// tFAW 34, tWR 24, tWTR_S 4, tWTR_L 12, tRTP 12, tREFI 12480, tRFC 560,
// BL8 on a DDR bus (4 tCK per burst), two ranks for the rank rules.
Params ddr4(uint32_t ranks = 1, const std::vector<std::string>& sets = {}) {
    config::GpuConfig c = config::defaults();
    config::set(c, "dram.preset=ddr4-3200");
    config::set(c, "dram.ranks=" + std::to_string(ranks));
    for (const auto& s : sets) config::set(c, s);
    return config::dram_params(c);
}

Address at(uint32_t rank, uint32_t group, uint32_t bank, uint32_t row) {
    Address a;
    a.rank = rank;
    a.bank_group = group;
    a.bank = bank;
    a.row = row;
    return a;
}

// Asserts that `c` is refused at t-1 and accepted at t, then issues it.
void edge(Channel& ch, Cmd c, const Address& a, uint64_t t) {
    EXPECT_FALSE(ch.allowed(c, a, t - 1)) << cmd_name(c) << " must wait until " << t;
    EXPECT_TRUE(ch.allowed(c, a, t))
        << cmd_name(c) << " is legal at " << t << " (earliest " << ch.earliest(c, a) << ")";
    ch.issue(c, a, t);
}

TEST(DramTiming, ActToReadIsTRCD) {
    Params p = ddr4();
    Channel ch(p);
    const Address a = at(0, 0, 0, 5);
    ch.issue(Cmd::ACT, a, 100);
    edge(ch, Cmd::RD, a, 100 + p.t.rcd);
}

TEST(DramTiming, ActToWriteIsTRCD) {
    Params p = ddr4();
    Channel ch(p);
    const Address a = at(0, 1, 2, 5);
    ch.issue(Cmd::ACT, a, 10);
    edge(ch, Cmd::WR, a, 10 + p.t.rcd);
}

TEST(DramTiming, ActToPreIsTRAS) {
    Params p = ddr4();
    Channel ch(p);
    const Address a = at(0, 0, 0, 1);
    ch.issue(Cmd::ACT, a, 0 + 1);
    edge(ch, Cmd::PRE, a, 1 + p.t.ras);
}

TEST(DramTiming, PreToActIsTRPAndActToActIsTRC) {
    Params p = ddr4();
    Channel ch(p);
    const Address a = at(0, 0, 0, 1), b = at(0, 0, 0, 2);
    ch.issue(Cmd::ACT, a, 1);
    ch.issue(Cmd::PRE, a, 1 + p.t.ras);
    // tRC = tRAS + tRP here, so the PRE's tRP and the ACT's tRC fall together.
    edge(ch, Cmd::ACT, b, 1 + p.t.ras + p.t.rp);
    EXPECT_EQ(p.t.rc, p.t.ras + p.t.rp);
}

TEST(DramTiming, ActToActSameBankIsTRCWhenLongerThanTRASPlusTRP) {
    Params p = ddr4(1, {"dram.trc=90"});
    Channel ch(p);
    const Address a = at(0, 0, 0, 1), b = at(0, 0, 0, 2);
    ch.issue(Cmd::ACT, a, 1);
    ch.issue(Cmd::PRE, a, 1 + p.t.ras);
    edge(ch, Cmd::ACT, b, 1 + 90);
}

TEST(DramTiming, ActToActOtherBankIsTRRD) {
    Params p = ddr4();
    Channel ch(p);
    ch.issue(Cmd::ACT, at(0, 0, 0, 1), 1);
    edge(ch, Cmd::ACT, at(0, 0, 1, 1), 1 + p.t.rrd_l);  // same bank group
    Channel ch2(p);
    ch2.issue(Cmd::ACT, at(0, 0, 0, 1), 1);
    edge(ch2, Cmd::ACT, at(0, 1, 0, 1), 1 + p.t.rrd_s);  // other bank group
    EXPECT_LT(p.t.rrd_s, p.t.rrd_l);
}

TEST(DramTiming, FifthActWaitsForTFAW) {
    Params p = ddr4();
    Channel ch(p);
    // Four ACTs to different groups, tRRD_S apart; the fifth must wait until
    // the first is tFAW old (34 > 4 * 4).
    for (uint32_t k = 0; k < 4; ++k) ch.issue(Cmd::ACT, at(0, k, 0, 1), 1 + k * p.t.rrd_s);
    edge(ch, Cmd::ACT, at(0, 0, 1, 1), 1 + p.t.faw);
    EXPECT_GT(p.t.faw, 4 * p.t.rrd_s);
}

TEST(DramTiming, ReadToReadIsTCCD) {
    Params p = ddr4();
    Channel ch(p);
    const Address a = at(0, 0, 0, 1), b = at(0, 0, 1, 1), c = at(0, 1, 0, 1);
    ch.issue(Cmd::ACT, a, 1);
    ch.issue(Cmd::ACT, b, 1 + p.t.rrd_l);
    ch.issue(Cmd::ACT, c, 1 + p.t.rrd_l + p.t.rrd_s);
    const uint64_t t = 100;
    ch.issue(Cmd::RD, a, t);
    edge(ch, Cmd::RD, b, t + p.t.ccd_l);              // same bank group
    edge(ch, Cmd::RD, c, t + p.t.ccd_l + p.t.ccd_s);  // other bank group
}

TEST(DramTiming, WriteToWriteIsTCCD) {
    Params p = ddr4();
    Channel ch(p);
    const Address a = at(0, 0, 0, 1), c = at(0, 1, 0, 1);
    ch.issue(Cmd::ACT, a, 1);
    ch.issue(Cmd::ACT, c, 1 + p.t.rrd_s);
    ch.issue(Cmd::WR, a, 100);
    edge(ch, Cmd::WR, c, 100 + p.t.ccd_s);
    // tCCD_L after its own group's write, tCCD_S after the other group's.
    edge(ch, Cmd::WR, a, std::max<uint64_t>(100 + p.t.ccd_l, 100 + 2 * p.t.ccd_s));
}

TEST(DramTiming, WriteToReadIsCWLPlusBurstPlusTWTR) {
    Params p = ddr4();
    Channel ch(p);
    const Address a = at(0, 0, 0, 1), b = at(0, 0, 1, 1), c = at(0, 1, 0, 1);
    ch.issue(Cmd::ACT, a, 1);
    ch.issue(Cmd::ACT, b, 1 + p.t.rrd_l);
    ch.issue(Cmd::ACT, c, 1 + p.t.rrd_l + p.t.rrd_s);
    ch.issue(Cmd::WR, a, 100);
    // Other bank group: tWTR_S after the end of the write data.
    edge(ch, Cmd::RD, c, 100 + p.t.cwl + p.t.burst + p.t.wtr_s);
    Channel ch2(p);
    ch2.issue(Cmd::ACT, a, 1);
    ch2.issue(Cmd::ACT, b, 1 + p.t.rrd_l);
    ch2.issue(Cmd::WR, a, 100);
    edge(ch2, Cmd::RD, b, 100 + p.t.cwl + p.t.burst + p.t.wtr_l);  // same group: tWTR_L
}

TEST(DramTiming, ReadToWriteTurnaround) {
    Params p = ddr4();
    Channel ch(p);
    const Address a = at(0, 0, 0, 1);
    ch.issue(Cmd::ACT, a, 1);
    ch.issue(Cmd::RD, a, 100);
    // RL + BL/2 + 2 - WL (JESD79-4 read-to-write, one-clock preambles).
    edge(ch, Cmd::WR, a, 100 + p.t.cl + p.t.burst + 2 - p.t.cwl);
}

TEST(DramTiming, ReadToPreIsTRTPAndWriteToPreIsTWR) {
    Params p = ddr4();
    Channel ch(p);
    const Address a = at(0, 0, 0, 1);
    ch.issue(Cmd::ACT, a, 1);
    ch.issue(Cmd::RD, a, 200);  // long after tRAS
    edge(ch, Cmd::PRE, a, 200 + p.t.rtp);
    Channel ch2(p);
    ch2.issue(Cmd::ACT, a, 1);
    ch2.issue(Cmd::WR, a, 200);
    edge(ch2, Cmd::PRE, a, 200 + p.t.cwl + p.t.burst + p.t.wr);
}

TEST(DramTiming, AutoPrechargeClosesTheBank) {
    Params p = ddr4();
    Channel ch(p);
    const Address a = at(0, 0, 0, 1), b = at(0, 0, 0, 2);
    ch.issue(Cmd::ACT, a, 1);
    ch.issue(Cmd::RDA, a, 200);
    EXPECT_FALSE(ch.open(a));
    edge(ch, Cmd::ACT, b, 200 + p.t.rtp + p.t.rp);
}

TEST(DramTiming, OtherRankColumnCommandsAreABurstAndTRTRSApart) {
    Params p = ddr4(2);
    Channel ch(p);
    const Address a = at(0, 0, 0, 1), b = at(1, 0, 0, 1);
    ch.issue(Cmd::ACT, a, 1);
    ch.issue(Cmd::ACT, b, 2);
    ch.issue(Cmd::RD, a, 100);
    edge(ch, Cmd::RD, b, 100 + p.t.burst + p.t.rtrs);
}

TEST(DramTiming, RefreshNeedsClosedBanksAndBlocksForTRFC) {
    Params p = ddr4();
    Channel ch(p);
    const Address a = at(0, 0, 0, 1);
    ch.issue(Cmd::ACT, a, 1);
    EXPECT_FALSE(ch.allowed(Cmd::REF, a, 1000)) << "REF with a bank open";
    ch.issue(Cmd::PRE, a, 1 + p.t.ras);
    edge(ch, Cmd::REF, a, 1 + p.t.ras + p.t.rp);
    edge(ch, Cmd::ACT, a, 1 + p.t.ras + p.t.rp + p.t.rfc);
}

TEST(DramTiming, IllegalIssueIsAnError) {
    Params p = ddr4();
    Channel ch(p);
    const Address a = at(0, 0, 0, 1);
    EXPECT_THROW(ch.issue(Cmd::RD, a, 5), Error) << "RD to a closed bank";
    ch.issue(Cmd::ACT, a, 5);
    EXPECT_THROW(ch.issue(Cmd::RD, a, 5 + p.t.rcd - 1), Error);
}

// --- The controller on request streams ------------------------------------------

std::vector<TraceRequest> sequential_reads(uint64_t n, uint64_t step, uint64_t every = 0) {
    std::vector<TraceRequest> r;
    for (uint64_t i = 0; i < n; ++i) r.push_back({i * step, false, i * every});
    return r;
}

double stream_efficiency(const Params& p, TraceResult* out = nullptr) {
    const TraceResult r = run_requests(p, sequential_reads(200000, p.org.burst_bytes()));
    const double seconds = double(r.cycles) * p.org.tck_ps * 1e-12;
    if (out) *out = r;
    return double(r.stats.read_bytes) / seconds / 1e9 / p.org.peak_gbps();
}

TEST(DramController, StreamingReadsReachTheEfficiencyTheTimingsAllow) {
    // One channel, open pages, a long sequential read stream. The default
    // mapping puts the bank group below the column, so successive bursts
    // alternate groups and go tCCD_S (= one burst) apart; rows open in other
    // banks while one is read, and only refresh takes the bus away: tRFC of
    // every tREFI.
    const Params p = ddr4();
    const auto reqs = sequential_reads(200000, p.org.burst_bytes());
    const TraceResult r = run_requests(p, reqs);
    const double bytes = double(r.stats.read_bytes);
    const double seconds = double(r.cycles) * p.org.tck_ps * 1e-12;
    const double efficiency = bytes / seconds / 1e9 / p.org.peak_gbps();
    const double refresh_bound = 1.0 - double(p.t.rfc) / double(p.t.refi);
    EXPECT_GT(efficiency, refresh_bound - 0.05) << "efficiency " << efficiency;
    EXPECT_LE(efficiency, 1.0);
    EXPECT_GT(r.stats.row_hits, r.stats.row_misses * 50);
    EXPECT_GT(r.stats.refreshes, 0u);
}

TEST(DramController, OneBankGroupStreamIsBoundByTCCDL) {
    // With the column lowest, a stream stays in one bank group for a whole
    // 128-burst row: reads are tCCD_L (8) apart while a burst is 4 tCK, so
    // the bus is half busy, except where the 32-entry queue straddles two
    // rows in two groups and can alternate them at tCCD_S.
    const Params p = ddr4(1, {"dram.address_mapping=ro,ba,bg,ra,co,ch"});
    const double e = stream_efficiency(p);
    const double bound = double(p.t.burst) / p.t.ccd_l;  // 0.5
    EXPECT_GT(e, bound * 0.95);
    EXPECT_LT(e, bound + 0.15);
    EXPECT_LT(e, stream_efficiency(ddr4()) - 0.2) << "interleaving bank groups must pay";
}

TEST(DramController, RowHitsMissesAndConflictsOnAHandMadeSequence) {
    // Address mapping ro,ba,bg,ra,co,ch with 64-byte bursts: the column is
    // bits 6..12, then rank (none), bank group 13..14, bank 15..16, row 17..
    const Params p = ddr4(1, {"dram.address_mapping=ro,ba,bg,ra,co,ch"});
    const uint64_t row = 1ull << 17, bank = 1ull << 15;
    const std::vector<TraceRequest> reqs = {
        {0, false, 0},             // bank 0 row 0: closed bank, a miss
        {64, false, 200},          // same row: hit
        {row, false, 400},         // bank 0 row 1: conflict
        {bank, false, 600},        // bank 1 row 0: miss
        {row + 128, false, 800},   // bank 0 row 1 again: hit
        {bank + 64, false, 1000},  // hit
        {0, false, 1200},          // bank 0 row 0: conflict
    };
    const TraceResult r = run_requests(p, reqs);
    EXPECT_EQ(r.stats.row_hits, 3u);
    EXPECT_EQ(r.stats.row_misses, 2u);
    EXPECT_EQ(r.stats.row_conflicts, 2u);
    EXPECT_EQ(r.stats.reads, 7u);
    // The first read: ACT then RD tRCD later, data CL + burst after that.
    EXPECT_EQ(r.stats.read_latencies.front(), p.t.rcd + p.t.cl + p.t.burst);
}

TEST(DramController, FirstReadyServesRowHitsBeforeOlderConflicts) {
    const Params p = ddr4(1, {"dram.address_mapping=ro,ba,bg,ra,co,ch"});
    const uint64_t row = 1ull << 17;
    // Row 0 is opened, then a conflict (row 1) and a hit (row 0) arrive
    // together: FR-FCFS serves the younger hit first.
    std::vector<TraceRequest> reqs = {{0, false, 0}, {row, false, 100}, {128, false, 100}};
    const TraceResult r = run_requests(p, reqs);
    EXPECT_EQ(r.stats.row_hits, 1u);
    EXPECT_EQ(r.stats.row_conflicts, 1u);
    ASSERT_EQ(r.stats.read_latencies.size(), 3u);
    EXPECT_EQ(r.stats.read_latencies[1], p.t.cl + p.t.burst) << "the hit, issued at once";
}

TEST(DramController, ClosedPageMakesEveryAccessAMiss) {
    const Params p = ddr4(1, {"dram.page_policy=closed"});
    const TraceResult r = run_requests(p, sequential_reads(1000, p.org.burst_bytes(), 10));
    EXPECT_EQ(r.stats.row_hits, 0u);
    EXPECT_EQ(r.stats.row_conflicts, 0u);
    EXPECT_EQ(r.stats.row_misses, 1000u);
}

TEST(DramController, RefreshEveryTREFI) {
    const Params p = ddr4();
    // Sparse reads for 20 refresh intervals.
    const uint64_t span = uint64_t(p.t.refi) * 20;
    const TraceResult r = run_requests(p, sequential_reads(2000, 4096, span / 2000));
    EXPECT_GE(r.stats.refreshes, 19u);
    EXPECT_LE(r.stats.refreshes, 21u);
    const Params off = ddr4(1, {"dram.refresh=false"});
    EXPECT_EQ(run_requests(off, sequential_reads(2000, 4096, span / 2000)).stats.refreshes, 0u);
}

TEST(DramController, RefreshStallsAreCounted) {
    const Params p = ddr4();
    // Reads arriving steadily through a refresh wait on it.
    const TraceResult r = run_requests(p, sequential_reads(40000, 64, 1));
    EXPECT_GT(r.stats.refresh_stall_cycles, 0u);
}

TEST(DramController, WritesDrainAndReadsForwardFromTheWriteQueue) {
    const Params p = ddr4();
    std::vector<TraceRequest> reqs;
    for (uint64_t i = 0; i < 100; ++i) reqs.push_back({i * 64, true, i});
    reqs.push_back({64 * 99, false, 100});  // the data is still queued
    const TraceResult r = run_requests(p, reqs);
    EXPECT_EQ(r.stats.writes, 100u);
    EXPECT_EQ(r.stats.forwarded_reads, 1u);
}

// Drives one channel's controller with a random mix of reads and writes
// over a few banks and rows (so there are hits, misses, conflicts, write
// drains, forwarded reads and refreshes), stepping it either every cycle or
// only at the cycles next_event() names and those a request arrives in.
// Returns every completion in order.
std::vector<Completion> random_run(const Params& p, bool every_cycle, Stats* stats) {
    Controller ctl(p, 0);
    uint64_t state = 12345;
    auto rnd = [&](uint64_t n) {
        state = state * 6364136223846793005ull + 1442695040888963407ull;
        return (state >> 33) % n;
    };
    struct Req {
        uint64_t address, cycle;
        bool write;
    };
    std::vector<Req> reqs;
    uint64_t t = 0;
    for (uint64_t i = 0; i < 6000; ++i) {
        t += rnd(4) == 0 ? rnd(60) : rnd(3);
        // Bank bits 13..16 (four of them used), row bits 17.. (three rows),
        // column bits 6..12: the mapping ro,ba,bg,ra,co,ch.
        const uint64_t a = (rnd(3) << 17) | (rnd(4) << 13) | (rnd(16) << 6);
        reqs.push_back({a, t, rnd(3) == 0});
    }
    std::vector<Completion> all, done;
    size_t next = 0;
    uint64_t now = 0, due = 0;
    while (next < reqs.size() || !ctl.idle()) {
        bool changed = false;
        while (next < reqs.size() && reqs[next].cycle <= now && ctl.can_accept(reqs[next].write)) {
            ctl.enqueue({reqs[next].address, reqs[next].write, next, now});
            ++next;
            changed = true;
        }
        if (ctl.idle())
            ctl.skip_idle(now);
        else if (every_cycle || changed || now >= due) {
            ctl.step(now, done);
            due = ctl.next_event(now);
        }
        all.insert(all.end(), done.begin(), done.end());
        done.clear();
        uint64_t t = ctl.idle() ? UINT64_MAX : due;
        if (every_cycle) t = now + 1;
        if (next < reqs.size()) t = std::min(t, std::max(now + 1, reqs[next].cycle));
        now = t;
    }
    *stats = ctl.stats();
    return all;
}

TEST(DramController, SteppingOnlyWhenNextEventSaysChangesNothing) {
    // The timing model steps a channel only at the cycle next_event() gave
    // after its last change; that must be exactly what stepping it every
    // cycle does. Small drain thresholds make the write queue start and
    // stop draining often (the drain decision follows the queue's length
    // as it changes, not the cycles the controller happens to be stepped).
    for (const bool closed : {false, true}) {
        std::vector<std::string> sets = {"dram.address_mapping=ro,ba,bg,ra,co,ch",
                                         "dram.write_drain_low=2", "dram.write_drain_high=6",
                                         "dram.queue_entries=12"};
        if (closed) sets.push_back("dram.page_policy=closed");
        const Params p = ddr4(1, sets);
        Stats a, b;
        const std::vector<Completion> every = random_run(p, true, &a);
        const std::vector<Completion> sparse = random_run(p, false, &b);
        ASSERT_EQ(every.size(), 6000u);
        ASSERT_EQ(sparse.size(), every.size());
        for (size_t i = 0; i < every.size(); ++i) {
            ASSERT_EQ(every[i].id, sparse[i].id) << "completion " << i;
            ASSERT_EQ(every[i].done, sparse[i].done) << "completion " << i;
        }
        EXPECT_EQ(a.row_hits, b.row_hits);
        EXPECT_EQ(a.row_conflicts, b.row_conflicts);
        EXPECT_EQ(a.refreshes, b.refreshes);
        EXPECT_EQ(a.forwarded_reads, b.forwarded_reads);
        EXPECT_GT(a.refreshes, 0u);
        EXPECT_GT(a.forwarded_reads, 0u);
        if (!closed) {
            EXPECT_GT(a.row_conflicts, 0u);
        }
    }
}

TEST(DramController, OneCommandPerClock) {
    // A row hit's RD and another bank group's ACT are both legal at cycle
    // 1000: the command bus takes one command a clock, however often the
    // controller is asked, so the ACT goes a clock after the RD.
    const Params p = ddr4(1, {"dram.address_mapping=ro,ba,bg,ra,co,ch", "dram.refresh=false"});
    Controller ctl(p, 0);
    std::vector<Completion> done;
    ctl.enqueue({0, false, 0, 0});
    for (uint64_t t = 0; done.empty(); ++t) ctl.step(t, done);  // opens bank group 0's row 0
    ctl.enqueue({64, false, 1, 1000});                          // a hit
    ctl.enqueue({1ull << 13, false, 2, 1000});                  // bank group 1: closed
    EXPECT_TRUE(ctl.step(1000, done));                          // the RD (first ready)
    EXPECT_EQ(ctl.stats().reads, 2u);
    EXPECT_FALSE(ctl.step(1000, done)) << "a second command in the same clock";
    EXPECT_EQ(ctl.stats().acts, 1u);
    EXPECT_EQ(ctl.next_event(1000), 1001u);
    EXPECT_TRUE(ctl.step(1001, done));  // the ACT
    EXPECT_EQ(ctl.stats().acts, 2u);
}

TEST(DramController, MoreChannelsMoreBandwidth) {
    const Params one = ddr4(1, {"dram.channels=1"}), two = ddr4(1, {"dram.channels=2"});
    const auto reqs = sequential_reads(50000, 64);
    const TraceResult a = run_requests(one, reqs), b = run_requests(two, reqs);
    EXPECT_LT(double(b.cycles), 0.6 * double(a.cycles));
}

// --- The approximate DRAM (latency by row outcome, bus reservations) ---------

TEST(DramApproximate, ReadLatencyFollowsTheRowOutcome) {
    // Mapping ro,ba,bg,ra,co,ch as above. Reads far enough apart that the
    // bus is free: a closed bank costs tRCD + CL + burst, the open row
    // CL + burst, another row tRP + tRCD + CL + burst (JESD79-4's ACT -> RD
    // tRCD, PRE -> ACT tRP; data CL after RD for BL/n).
    const Params p = ddr4(1, {"dram.address_mapping=ro,ba,bg,ra,co,ch", "dram.refresh=false"});
    Approximate a(p);
    const uint64_t row = 1ull << 17, bank = 1ull << 15;
    EXPECT_EQ(a.access(0, false, 0), p.t.rcd + p.t.cl + p.t.burst);
    EXPECT_EQ(a.access(64, false, 200), 200 + p.t.cl + p.t.burst);
    EXPECT_EQ(a.access(row, false, 400), 400 + p.t.rp + p.t.rcd + p.t.cl + p.t.burst);
    EXPECT_EQ(a.access(bank, false, 600), 600 + p.t.rcd + p.t.cl + p.t.burst);
    EXPECT_EQ(a.access(row + 128, false, 800), 800 + p.t.cl + p.t.burst);
    const Stats& s = a.stats();
    EXPECT_EQ(s.row_hits, 2u);
    EXPECT_EQ(s.row_misses, 2u);
    EXPECT_EQ(s.row_conflicts, 1u);
    EXPECT_EQ(s.acts, 3u);
    EXPECT_EQ(s.reads, 5u);
    EXPECT_EQ(s.read_latency_sum, 5 * (p.t.cl + p.t.burst) + 3 * p.t.rcd + p.t.rp);
}

TEST(DramApproximate, AnActWaitsTRCAfterItsBanksLastAndTRRDAfterItsChannelsInTime) {
    const Params p = ddr4(1, {"dram.address_mapping=ro,ba,bg,ra,co,ch", "dram.refresh=false"});
    const uint64_t row = 1ull << 17;
    {
        // A conflict soon after the bank's ACT at 0: ACT -> ACT same bank is
        // tRC (74) even though tRP alone would allow it at 10 + 22.
        Approximate a(p);
        a.access(0, false, 0);
        EXPECT_EQ(a.access(row, false, 10), p.t.rc + p.t.rcd + p.t.cl + p.t.burst);
    }
    {
        // The same two requests made the other way round in call order: the
        // bank's ACT at 1000 lies in the later request's future, so it is not
        // waited for (the detailed controller would have served the earlier
        // request first); only the data bus, taken up to 1048, delays it.
        Approximate a(p);
        const uint64_t first = a.access(0, false, 1000);
        EXPECT_EQ(first, 1000 + p.t.rcd + p.t.cl + p.t.burst);
        EXPECT_EQ(a.access(row, false, 500), first + p.t.burst)
            << "not 1000 + tRC + tRCD + CL + burst";
    }
    {
        // LPDDR4-3200 (tRRD 16, a burst 8 tCK): two reads at 0 to two banks
        // of one channel; the second ACT waits tRRD for the first.
        const Params l =
            ddr4(1, {"dram.preset=lpddr4-3200", "dram.channels=1", "dram.refresh=false"});
        Approximate a(l);
        a.access(0, false, 0);
        uint64_t other = 0;  // the lowest address bit that selects another bank
        for (uint32_t bit = 0; bit < 40 && !other; ++bit)
            if (decode(l.org, 1ull << bit).bank != 0) other = 1ull << bit;
        ASSERT_NE(other, 0u);
        ASSERT_EQ(decode(l.org, other).row, 0u);
        EXPECT_EQ(a.access(other, false, 0), l.t.rrd_s + l.t.rcd + l.t.cl + l.t.burst);
    }
}

TEST(DramApproximate, BurstsOfOneChannelQueueOnItsBusAndOtherChannelsDoNot) {
    // Two channels, the channel bit lowest (the default mapping
    // ro,ba,ra,co,bg,ch): bursts 0
    // and 64 are on channels 0 and 1, 128 on channel 0 again (another bank
    // group). Three reads at once to closed banks: the two on channel 0
    // share its bus.
    const Params p = ddr4(1, {"dram.channels=2", "dram.refresh=false"});
    Approximate a(p);
    const uint64_t unloaded = p.t.rcd + p.t.cl + p.t.burst;
    const uint64_t first = a.access(0, false, 0);
    EXPECT_EQ(first, unloaded);
    EXPECT_EQ(a.access(p.org.burst_bytes(), false, 0), unloaded)
        << "the other channel's bus is free";
    const uint64_t third = a.access(2 * p.org.burst_bytes(), false, 0);
    EXPECT_GE(third, first + p.t.burst) << "one channel moves one burst at a time";
    EXPECT_EQ(a.data_busy_cycles(0), 2 * p.t.burst);
    EXPECT_EQ(a.data_busy_cycles(1), p.t.burst);
    EXPECT_EQ(a.bytes(0), 2 * p.org.burst_bytes());
}

TEST(DramApproximate, WritesArePostedAndDrainedInBatchesThatHoldTheBus) {
    // write_high - write_low writes fill a batch; the batch then takes the
    // bus for its bursts plus the turnarounds, and a read that arrives at
    // once waits behind it (the detailed controller drains the same way).
    const Params p = ddr4(1, {"dram.address_mapping=ro,ba,bg,ra,co,ch", "dram.refresh=false"});
    Approximate a(p);
    const uint32_t batch = p.org.write_high - p.org.write_low;
    ASSERT_GT(batch, 1u);
    for (uint32_t i = 0; i + 1 < batch; ++i)
        EXPECT_EQ(a.access(uint64_t(i) * 64, true, 0), p.t.cwl + p.t.burst) << "posted";
    // The batch is not full: a read to the open row goes straight through.
    EXPECT_EQ(a.access(0, false, 0), p.t.cl + p.t.burst);
    const uint64_t bus_after_read = p.t.cl + p.t.burst;
    a.access(uint64_t(batch) * 64, true, 0);  // fills the batch: it drains now
    const uint64_t drain_start = std::max<uint64_t>(p.t.cwl, bus_after_read + 2);
    const uint64_t drain_end = drain_start + uint64_t(batch) * p.t.burst + p.t.wtr_s;
    EXPECT_EQ(a.access(64, false, 0), drain_end + p.t.burst)
        << "a read waits for the drain and the turnaround";
    EXPECT_EQ(a.stats().writes, batch);
}

TEST(DramApproximate, RefreshTakesTheBusForTRFCAndClosesTheRows) {
    const Params p = ddr4(1, {"dram.address_mapping=ro,ba,bg,ra,co,ch"});
    Approximate a(p);
    a.access(0, false, 0);  // opens row 0 of bank 0
    // A read whose burst would overlap the refresh at tREFI waits for tRFC,
    // and finds its row closed (a miss, not a hit).
    const uint64_t arrival = p.t.refi - p.t.cl;
    const uint64_t done = a.access(64, false, arrival);
    EXPECT_EQ(done, p.t.refi + p.t.rfc + p.t.burst);
    EXPECT_EQ(a.stats().refreshes, 1u);
    EXPECT_EQ(a.refresh_stall_cycles(0), p.t.refi + p.t.rfc - (arrival + p.t.cl));
    EXPECT_EQ(a.stats().row_hits, 1u) << "priced before the refresh closed the row";
    a.access(128, false, p.t.refi + p.t.rfc + 100);
    EXPECT_EQ(a.stats().row_misses, 2u) << "refresh closed row 0";
}

TEST(DramApproximate, ClosedPageMakesEveryReadAMiss) {
    const Params p = ddr4(1, {"dram.page_policy=closed", "dram.refresh=false"});
    Approximate a(p);
    for (uint64_t i = 0; i < 10; ++i)
        EXPECT_EQ(a.access(i * 64, false, i * 100), i * 100 + p.t.rcd + p.t.cl + p.t.burst);
    EXPECT_EQ(a.stats().row_misses, 10u);
    EXPECT_EQ(a.stats().row_hits, 0u);
}

TEST(DramTrace, ParsesTheCommonFormatAndNamesBadLines) {
    const std::string path = ::testing::TempDir() + "/dram_trace.txt";
    {
        std::ofstream f(path);
        f << "# comment\n0x1000 READ 0\n0x2040 WRITE 5\n\n0x3000 read 9\n";
    }
    const auto reqs = parse_trace(path);
    ASSERT_EQ(reqs.size(), 3u);
    EXPECT_EQ(reqs[1].address, 0x2040u);
    EXPECT_TRUE(reqs[1].write);
    EXPECT_EQ(reqs[2].cycle, 9u);
    {
        std::ofstream f(path);
        f << "0x1000 READ 0\n0x2000 FETCH 3\n";
    }
    try {
        parse_trace(path);
        FAIL() << "expected an error";
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("line 2"), std::string::npos) << e.what();
        EXPECT_NE(std::string(e.what()).find("READ or WRITE"), std::string::npos) << e.what();
    }
    {
        std::ofstream f(path);
        f << "zz READ 0\n";
    }
    EXPECT_THROW(parse_trace(path), Error);
}

TEST(DramPresets, EveryPresetLoadsAndHasItsPeak) {
    struct Case {
        const char* name;
        double gbps;
    } cases[] = {
        {"ddr4-3200", 25.6}, {"lpddr4-3200", 25.6}, {"gddr5-7000", 112.0}, {"gddr6-14000", 224.0}};
    for (const auto& c : cases) {
        config::GpuConfig g = config::defaults();
        config::set(g, std::string("dram.preset=") + c.name);
        const Params p = config::dram_params(g);
        EXPECT_NEAR(p.org.peak_gbps(), c.gbps, c.gbps * 0.01) << c.name;
        // A short stream runs on each.
        EXPECT_EQ(run_requests(p, sequential_reads(1000, p.org.burst_bytes())).stats.reads, 1000u)
            << c.name;
    }
}

}  // namespace
}  // namespace gpusim::dram
