// Register allocation of the lowering (shader/regalloc.hpp): live intervals
// over linear code with structured loops, and linear scan.

#include <gtest/gtest.h>

#include <random>

#include "shader/regalloc.hpp"

namespace gpusim::shader::regalloc {
namespace {

// Code of `n` instructions where register r is touched at the given positions.
Code code(uint32_t n, const std::vector<std::vector<uint32_t>>& touched_at,
          std::vector<bool> mut = {}) {
    Code c;
    c.vregs = uint32_t(touched_at.size());
    c.touches.resize(n);
    for (uint32_t r = 0; r < touched_at.size(); ++r)
        for (uint32_t pos : touched_at[r]) c.touches[pos].push_back(r);
    c.mutable_vreg = mut.empty() ? std::vector<bool>(c.vregs, false) : mut;
    return c;
}

TEST(Regalloc, IntervalsThatDoNotOverlapShareARegisterAndOverlappingOnesDoNot) {
    const Code c = code(8, {{0, 2}, {3, 5}, {1, 4}});
    const auto live = live_intervals(c);
    EXPECT_EQ(live[0].start, 0u);
    EXPECT_EQ(live[0].end, 2u);
    const Assignment a = linear_scan(live, 0);
    EXPECT_EQ(a.phys[0], a.phys[1]) << "r1 starts after r0 ends";
    EXPECT_NE(a.phys[2], a.phys[0]);
    EXPECT_NE(a.phys[2], a.phys[1]);
    EXPECT_EQ(a.used, 2u);
}

TEST(Regalloc, AValueLiveIntoALoopLivesToItsEnd) {
    // Defined at 1, read at 4 inside the loop 3..8: the next iteration reads
    // it again, so it must survive to the ENDLOOP.
    Code c = code(10, {{1, 4}});
    c.loops = {{3, 8}};
    const auto live = live_intervals(c);
    EXPECT_EQ(live[0].start, 1u);
    EXPECT_EQ(live[0].end, 8u);
}

TEST(Regalloc, AValueMadeAndReadInsideOneIterationStaysShort) {
    Code c = code(10, {{4, 5}});
    c.loops = {{3, 8}};
    const auto live = live_intervals(c);
    EXPECT_EQ(live[0].start, 4u);
    EXPECT_EQ(live[0].end, 5u);
}

TEST(Regalloc, AVariableTouchedInALoopLivesAcrossTheWholeLoop) {
    // Written at 5 and nowhere else: its value flows round the back edge.
    Code c = code(10, {{5}}, {true});
    c.loops = {{3, 8}};
    const auto live = live_intervals(c);
    EXPECT_EQ(live[0].start, 3u);
    EXPECT_EQ(live[0].end, 8u);
}

TEST(Regalloc, NestedLoopsWidenUntilNothingMoves) {
    // A variable of the inner loop 4..6 inside the outer loop 2..9, and a
    // value made before both and read in the inner one.
    Code c = code(12, {{5}, {0, 5}}, {true, false});
    c.loops = {{4, 6}, {2, 9}};
    const auto live = live_intervals(c);
    EXPECT_EQ(live[0].start, 2u);
    EXPECT_EQ(live[0].end, 9u);
    EXPECT_EQ(live[1].start, 0u);
    EXPECT_EQ(live[1].end, 9u);
}

TEST(Regalloc, InputsLiveFromTheStartAndOutputsToTheEnd) {
    Code c = code(10, {{4}, {2}});
    c.inputs = {0};
    c.outputs = {1};
    const auto live = live_intervals(c);
    EXPECT_EQ(live[0].start, 0u);
    EXPECT_EQ(live[0].end, 4u);
    EXPECT_EQ(live[1].start, 0u);
    EXPECT_EQ(live[1].end, 9u);
}

TEST(Regalloc, ReservedRegistersAreNeverHandedOut) {
    const Assignment a = linear_scan(live_intervals(code(4, {{0, 1}, {1, 2}})), 3);
    EXPECT_GE(a.phys[0], 3u);
    EXPECT_GE(a.phys[1], 3u);
    EXPECT_EQ(a.used, 5u);
}

TEST(Regalloc, RandomCodeNeverSharesARegisterBetweenLiveIntervalsAndUsesTheFewestPossible) {
    std::mt19937 rng(7);
    for (int trial = 0; trial < 200; ++trial) {
        const uint32_t n = 2 + rng() % 60, regs = 1 + rng() % 40;
        std::vector<std::vector<uint32_t>> at(regs);
        std::vector<bool> mut(regs);
        for (uint32_t r = 0; r < regs; ++r) {
            for (uint32_t k = 0, m = 1 + rng() % 3; k < m; ++k) at[r].push_back(rng() % n);
            mut[r] = rng() % 2;
        }
        Code c = code(n, at, mut);
        const uint32_t ls = rng() % n, le = ls + rng() % (n - ls);
        c.loops = {{ls, le}};
        const auto live = live_intervals(c);
        const uint32_t reserved = rng() % 3;
        const Assignment a = linear_scan(live, reserved);
        size_t most = 0;
        for (uint32_t pos = 0; pos < n; ++pos) {
            size_t here = 0;
            for (const Interval& i : live) here += i.start <= pos && pos <= i.end;
            most = std::max(most, here);
        }
        for (uint32_t x = 0; x < regs; ++x) {
            EXPECT_GE(a.phys[x], reserved);
            for (uint32_t y = x + 1; y < regs; ++y)
                if (live[x].overlaps(live[y]))
                    EXPECT_NE(a.phys[x], a.phys[y])
                        << "trial " << trial << ": r" << x << ", r" << y;
        }
        // Intervals on a line need as many registers as the most live at
        // once, and linear scan in order of start finds that many.
        EXPECT_EQ(a.used, reserved + most) << "trial " << trial;
    }
}

}  // namespace
}  // namespace gpusim::shader::regalloc
