#pragma once

// A cache's tag array and its miss-status holding registers, plain C++ with
// no notion of time: the SystemC cache modules call these and charge the
// latencies. Set-associative, write-back and write-allocate; data stays in
// GPU memory, so only tags, valid and dirty bits are kept.

#include <cstddef>
#include <cstdint>
#include <unordered_map>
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
template <typename Waiter>
class Mshrs {
public:
    explicit Mshrs(uint32_t entries) : entries_(entries) {}
    enum class Result { Allocated, Merged, Full };
    Result add(uint64_t line, const Waiter& w) {
        if (auto it = table_.find(line); it != table_.end()) {
            it->second.push_back(w);
            ++merges_;
            return Result::Merged;
        }
        if (table_.size() >= entries_) return Result::Full;
        table_[line].push_back(w);
        return Result::Allocated;
    }
    bool pending(uint64_t line) const { return table_.count(line) != 0; }
    // The line arrived: its waiters, oldest first; the entry is freed.
    std::vector<Waiter> complete(uint64_t line) {
        auto it = table_.find(line);
        if (it == table_.end()) return {};
        std::vector<Waiter> w = std::move(it->second);
        table_.erase(it);
        return w;
    }
    size_t in_use() const { return table_.size(); }
    bool full() const { return table_.size() >= entries_; }
    uint64_t merges() const { return merges_; }

private:
    uint32_t entries_;
    std::unordered_map<uint64_t, std::vector<Waiter>> table_;
    uint64_t merges_ = 0;
};

}  // namespace gpusim::mem
