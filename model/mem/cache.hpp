#pragma once

// A cache's tag array and its miss-status holding registers, plain C++ with
// no notion of time: the SystemC cache modules call these and charge the
// latencies. Set-associative, write-back and write-allocate; data stays in
// GPU memory, so only tags, valid and dirty bits are kept.

#include <cstddef>
#include <cstdint>
#include <vector>

namespace gpusim::mem {

enum class Replacement : uint8_t { LRU, FIFO };

struct CacheGeometry {
    uint32_t size_bytes = 16384;
    uint32_t ways = 4;
    uint32_t line_bytes = 64;
    Replacement replacement = Replacement::LRU;
    uint32_t sets() const { return size_bytes / line_bytes / ways; }
};

struct CacheCounters {
    uint64_t hits = 0, misses = 0, evictions = 0, writebacks = 0;
};

class Cache {
  public:
    explicit Cache(const CacheGeometry& g);

    const CacheGeometry& geometry() const { return g_; }
    // A lookup of `line` (address / line size): on a hit updates the
    // replacement order and, for a write, marks the line dirty.
    bool access(uint64_t line, bool write);
    bool contains(uint64_t line) const;
    struct Victim {
        bool valid = false;
        bool dirty = false;
        uint8_t owner = 0;
        uint64_t line = 0;
    };
    // Installs `line` (after a miss) and returns what it replaced. `owner`
    // is the caller's tag for the line (the timing caches keep the client
    // whose miss filled it); a line already there takes the new owner.
    Victim fill(uint64_t line, bool dirty, uint8_t owner = 0);
    // Writes back every dirty line (fn(line, owner)) and keeps them, clean.
    template <typename Fn>
    void clean(Fn&& fn) {
        for (Way& w : ways_)
            if (w.valid && w.dirty) {
                w.dirty = false;
                ++c_.writebacks;
                fn(w.tag, w.owner);
            }
    }
    void invalidate_all();
    const CacheCounters& counters() const { return c_; }

  private:
    struct Way {
        uint64_t tag = 0;
        uint64_t stamp = 0;  // last use (LRU) or fill (FIFO)
        bool valid = false, dirty = false;
        uint8_t owner = 0;
    };
    Way* find(uint64_t line);
    const Way* find(uint64_t line) const { return const_cast<Cache*>(this)->find(line); }

    CacheGeometry g_;
    uint32_t sets_, set_mask_;
    std::vector<Way> ways_;
    uint64_t clock_ = 0;
    CacheCounters c_;
};

// Outstanding misses: one entry per line, with the requests waiting on it.
// The entries are a fixed pool found through an open-addressed index
// (linear probing, deletion by backward shift), and their waiter lists keep
// their storage, so a miss allocates nothing once the pool has warmed up.
template <typename Waiter>
class Mshrs {
  public:
    explicit Mshrs(uint32_t entries) : entries_(entries), pool_(entries) {
        size_t cap = 4;
        while (cap < size_t(entries) * 2) cap *= 2;
        index_.assign(cap, kEmpty);
        mask_ = cap - 1;
        free_.reserve(entries);
        for (uint32_t i = entries; i-- > 0;) free_.push_back(i);
    }
    enum class Result { Allocated, Merged, Full };
    Result add(uint64_t line, const Waiter& w) {
        size_t h = home(line);
        for (; index_[h] != kEmpty; h = (h + 1) & mask_) {
            Entry& e = pool_[index_[h]];
            if (e.line == line) {
                e.waiters.push_back(w);
                ++merges_;
                return Result::Merged;
            }
        }
        if (free_.empty()) return Result::Full;
        const uint32_t slot = free_.back();
        free_.pop_back();
        index_[h] = slot;
        pool_[slot].line = line;
        pool_[slot].waiters.push_back(w);
        return Result::Allocated;
    }
    bool pending(uint64_t line) const { return find(line) != npos; }
    // The line arrived: its waiters, oldest first, swapped into `out`
    // (cleared first; its storage goes back to the pool); the entry is freed.
    void complete(uint64_t line, std::vector<Waiter>& out) {
        out.clear();
        const size_t at = find(line);
        if (at == npos) return;
        const uint32_t slot = index_[at];
        out.swap(pool_[slot].waiters);
        free_.push_back(slot);
        // Backward-shift deletion: later entries of the probe run move up
        // into the hole when their home is not between it and them.
        size_t hole = at;
        for (size_t j = (at + 1) & mask_; index_[j] != kEmpty; j = (j + 1) & mask_) {
            const size_t k = home(pool_[index_[j]].line);
            if (((j - k) & mask_) >= ((j - hole) & mask_)) {
                index_[hole] = index_[j];
                hole = j;
            }
        }
        index_[hole] = kEmpty;
    }
    size_t in_use() const { return entries_ - free_.size(); }
    bool full() const { return free_.empty(); }
    uint64_t merges() const { return merges_; }

  private:
    static constexpr uint32_t kEmpty = UINT32_MAX;
    static constexpr size_t npos = SIZE_MAX;
    struct Entry {
        uint64_t line = 0;
        std::vector<Waiter> waiters;
    };
    size_t home(uint64_t line) const {
        return size_t((line * 0x9e3779b97f4a7c15ull) >> 20) & mask_;
    }
    size_t find(uint64_t line) const {
        for (size_t h = home(line); index_[h] != kEmpty; h = (h + 1) & mask_)
            if (pool_[index_[h]].line == line) return h;
        return npos;
    }

    uint32_t entries_;
    std::vector<Entry> pool_;
    std::vector<uint32_t> index_;  // pool slot, or kEmpty
    std::vector<uint32_t> free_;   // free pool slots
    size_t mask_ = 0;
    uint64_t merges_ = 0;
};

}  // namespace gpusim::mem
