// The cache tag array and MSHRs on hand-made access sequences: hits,
// misses, evictions in LRU and FIFO order, write-back of dirty victims, and
// MSHR merges and exhaustion.

#include <gtest/gtest.h>

#include <map>
#include <random>

#include "common/error.hpp"
#include "mem/cache.hpp"

namespace gpusim::mem {
namespace {

// Two sets of two ways: lines with the same parity share a set.
CacheGeometry tiny(Replacement r = Replacement::LRU) {
    return {4 * 64, 2, 64, r};
}

TEST(Cache, MissThenHit) {
    Cache c(tiny());
    EXPECT_FALSE(c.access(10, false));
    c.fill(10, false);
    EXPECT_TRUE(c.access(10, false));
    EXPECT_EQ(c.counters().hits, 1u);
    EXPECT_EQ(c.counters().misses, 1u);
}

TEST(Cache, LruEvictsTheLeastRecentlyUsed) {
    Cache c(tiny());
    c.fill(0, false);
    c.fill(2, false);    // set 0 full: {0, 2}
    c.access(0, false);  // 2 is now least recent
    const Cache::Victim v = c.fill(4, false);
    EXPECT_TRUE(v.valid);
    EXPECT_EQ(v.line, 2u);
    EXPECT_TRUE(c.contains(0));
    EXPECT_FALSE(c.contains(2));
    EXPECT_EQ(c.counters().evictions, 1u);
}

TEST(Cache, FifoEvictsTheOldestFill) {
    Cache c(tiny(Replacement::FIFO));
    c.fill(0, false);
    c.fill(2, false);
    c.access(0, false);  // use does not matter to FIFO
    EXPECT_EQ(c.fill(4, false).line, 0u);
}

TEST(Cache, SetsAreIndependent) {
    Cache c(tiny());
    c.fill(0, false);
    c.fill(2, false);
    EXPECT_FALSE(c.fill(1, false).valid) << "line 1 goes to the other set";
    EXPECT_FALSE(c.fill(3, false).valid);
}

TEST(Cache, DirtyVictimsAreWrittenBack) {
    Cache c(tiny());
    c.fill(0, false);
    c.access(0, true);  // write hit: dirty
    c.fill(2, false);
    const Cache::Victim v = c.fill(4, false);  // evicts 0 (LRU)
    EXPECT_TRUE(v.dirty);
    EXPECT_EQ(v.line, 0u);
    EXPECT_EQ(c.counters().writebacks, 1u);
    const Cache::Victim clean = c.fill(6, false);  // evicts 2, clean
    EXPECT_FALSE(clean.dirty);
    EXPECT_EQ(c.counters().writebacks, 1u);
}

TEST(Cache, CleanWritesBackEveryDirtyLineOnce) {
    Cache c(tiny());
    c.fill(0, true);
    c.fill(1, true);
    c.fill(2, false);
    std::vector<uint64_t> out;
    c.clean([&](uint64_t l, uint8_t) { out.push_back(l); });
    std::sort(out.begin(), out.end());
    EXPECT_EQ(out, (std::vector<uint64_t>{0, 1}));
    out.clear();
    c.clean([&](uint64_t l, uint8_t) { out.push_back(l); });
    EXPECT_TRUE(out.empty());
    EXPECT_TRUE(c.contains(0));
}

TEST(Cache, EachLineKeepsItsOwnerUntilItLeaves) {
    // The timing caches tag each line with the client whose miss filled it,
    // so a write-back is charged to that client. The tag travels with the
    // line: out with its victim, through clean(), and a refill of a line
    // that is already there takes the new owner.
    Cache c(tiny());
    c.fill(0, true, 3);
    c.fill(2, true, 5);
    c.fill(2, false, 6);  // already there: still dirty, now owner 6
    std::vector<std::pair<uint64_t, uint8_t>> cleaned;
    c.clean([&](uint64_t l, uint8_t o) { cleaned.push_back({l, o}); });
    std::sort(cleaned.begin(), cleaned.end());
    EXPECT_EQ(cleaned, (std::vector<std::pair<uint64_t, uint8_t>>{{0, 3}, {2, 6}}));
    c.access(0, true);
    const Cache::Victim v = c.fill(4, false, 1);  // set 0 is full: evicts 2 (least recently used)
    ASSERT_TRUE(v.valid);
    EXPECT_EQ(v.line, 2u);
    EXPECT_EQ(v.owner, 6);
    const Cache::Victim w = c.fill(6, false, 1);  // evicts 0, dirty again
    EXPECT_EQ(w.line, 0u);
    EXPECT_TRUE(w.dirty);
    EXPECT_EQ(w.owner, 3);
}

TEST(Cache, ImpossibleGeometryIsAnError) {
    EXPECT_THROW(Cache({100, 4, 64, Replacement::LRU}), Error);
    EXPECT_THROW(Cache({3 * 64 * 2, 2, 64, Replacement::LRU}), Error) << "three sets";
}

TEST(Mshrs, MergesAndFills) {
    Mshrs<int> m(2);
    EXPECT_EQ(m.add(7, 1), Mshrs<int>::Result::Allocated);
    EXPECT_EQ(m.add(7, 2), Mshrs<int>::Result::Merged);
    EXPECT_EQ(m.add(8, 3), Mshrs<int>::Result::Allocated);
    EXPECT_EQ(m.add(9, 4), Mshrs<int>::Result::Full);
    EXPECT_EQ(m.merges(), 1u);
    std::vector<int> waiters;
    m.complete(7, waiters);
    EXPECT_EQ(waiters, (std::vector<int>{1, 2}));
    EXPECT_FALSE(m.pending(7));
    EXPECT_EQ(m.add(9, 4), Mshrs<int>::Result::Allocated);
    EXPECT_EQ(m.in_use(), 2u);
}

TEST(Mshrs, AgreeWithAPlainMapThroughAMillionRandomMissesAndFills) {
    // The open-addressed index against a std::map of the same misses: lines
    // drawn from a small range (so probe runs collide and deletions shift
    // them), every result, every waiter list and the occupancy compared.
    for (uint32_t entries : {1u, 3u, 16u, 64u}) {
        Mshrs<uint32_t> m(entries);
        std::map<uint64_t, std::vector<uint32_t>> ref;
        std::mt19937_64 rng(entries);
        std::vector<uint32_t> got;
        uint64_t merges = 0;
        for (uint32_t i = 0; i < 250000; ++i) {
            // Lines that share low bits and lines far apart.
            const uint64_t line =
                (rng() % (3 * entries + 2)) * ((i & 1) ? 1 : 4096) + (i % 7 == 0 ? 1ull << 40 : 0);
            if (rng() % 3) {
                const auto r = m.add(line, i);
                if (ref.count(line)) {
                    ASSERT_EQ(r, Mshrs<uint32_t>::Result::Merged);
                    ref[line].push_back(i);
                    ++merges;
                } else if (ref.size() == entries) {
                    ASSERT_EQ(r, Mshrs<uint32_t>::Result::Full);
                } else {
                    ASSERT_EQ(r, Mshrs<uint32_t>::Result::Allocated);
                    ref[line].push_back(i);
                }
            } else {
                m.complete(line, got);
                const auto it = ref.find(line);
                ASSERT_EQ(got, it == ref.end() ? std::vector<uint32_t>{} : it->second)
                    << "line " << line;
                if (it != ref.end()) ref.erase(it);
            }
            ASSERT_EQ(m.in_use(), ref.size());
            ASSERT_EQ(m.full(), ref.size() == entries);
            ASSERT_EQ(m.pending(line), ref.count(line) != 0);
        }
        for (const auto& [line, w] : ref) EXPECT_TRUE(m.pending(line));
        EXPECT_EQ(m.merges(), merges);
    }
}

}  // namespace
}  // namespace gpusim::mem
