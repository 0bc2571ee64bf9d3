#pragma once

// Timing statistics (plain C++, no SystemC). Every counter lives in one
// registry, so that a snapshot is one copy and a frame's or a draw's figures
// are differences of snapshots. Each block declares its counters once, in a
// stats struct of named fields with units and descriptions (GPUSIM_STATS,
// after func::Counters), and counts into those fields; readers (the report,
// the draw policies, the timeline) take the same fields out of snapshots,
// so a misspelt statistic does not compile. The registry keeps each
// counter's hierarchical name ("core0.stall.texture") only for the report's
// JSON.

#include <cstdint>
#include <deque>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

namespace gpusim::gpu {

using Snapshot = std::vector<uint64_t>;

// One counter: where the model counts, and its place in a snapshot.
class Counter {
  public:
    Counter() = default;
    Counter& operator+=(uint64_t d) {
        *v_ += d;
        return *this;
    }
    Counter& operator-=(uint64_t d) {
        *v_ -= d;
        return *this;
    }
    Counter& operator++() {
        ++*v_;
        return *this;
    }
    Counter& operator--() {
        --*v_;
        return *this;
    }
    void set(uint64_t x) { *v_ = x; }
    uint64_t value() const { return *v_; }
    bool declared() const { return v_ != nullptr; }
    size_t index() const { return index_; }
    // Its value in a snapshot, and its growth between two.
    uint64_t in(const Snapshot& s) const { return s[index_]; }
    uint64_t delta(const Snapshot& before, const Snapshot& after) const {
        return after[index_] - before[index_];
    }

  private:
    friend class Stats;
    uint64_t* v_ = nullptr;
    uint32_t index_ = 0;
};

class Stats {
  public:
    struct Info {
        std::string name, unit, description;
    };
    Counter add(const std::string& name, const std::string& unit, const std::string& description);
    // A source of counts kept elsewhere (the DRAM controllers' own) that is
    // copied into its counters before each snapshot.
    void on_snapshot(std::function<void()> sync) { syncs_.push_back(std::move(sync)); }
    Snapshot snapshot();
    const std::vector<Info>& info() const { return info_; }
    size_t size() const { return info_.size(); }

  private:
    std::deque<uint64_t> values_;
    std::vector<Info> info_;
    std::vector<std::function<void()>> syncs_;
};

#define GPUSIM_STAT_FIELD(field, unit, description) ::gpusim::gpu::Counter field;
#define GPUSIM_STAT_DECLARE(field, unit, description) \
    field = s.add(prefix + "." #field, unit, description);
// The fields of a stats struct and declare(), which names each "PREFIX.field":
//   #define GPUSIM_ROP_STATS(X) X(pixels_written, "pixels", "colour writes") ...
//   struct RopStats { GPUSIM_STATS(GPUSIM_ROP_STATS) };
#define GPUSIM_STATS(LIST)                                             \
    LIST(GPUSIM_STAT_FIELD)                                            \
    void declare(::gpusim::gpu::Stats& s, const std::string& prefix) { \
        LIST(GPUSIM_STAT_DECLARE)                                      \
    }

// A block's stall causes: GPUSIM_STALLS(RopStall, Memory) declares the enum
// and names its causes by the enumerators in snake case ("memory";
// MshrFull is "mshr_full").
template <typename Cause>
struct StallTraits;
std::vector<std::string> stall_names_of(std::string_view enumerators);
#define GPUSIM_STALLS(Name, ...)                                       \
    enum class Name : uint8_t { __VA_ARGS__ };                         \
    template <>                                                        \
    struct StallTraits<Name> {                                         \
        static constexpr std::string_view kEnumerators = #__VA_ARGS__; \
    };
GPUSIM_STALLS(NoStall)  // a block that never stalls (the texture units' filtering pipelines)

struct Clock;

// A hardware block's time in its clock's cycles: busy, stalled by cause,
// idle (the rest of the stretch). The report's utilisation and bottleneck.
struct Block {
    uint32_t id = 0;  // its place in the Context's blocks
    std::string name;
    std::string group;   // the report averages like blocks (every core's is "shader")
    bool cache = false;  // a cache's port: never the bottleneck
    const Clock* clock = nullptr;
    Counter busy;
    std::vector<std::string> causes;
    std::vector<Counter> stalls;  // per cause
    bool per_draw = false;        // its busy cycles are charged to draws (Context::busy)
};

// A block's time with its causes as its own enum.
template <typename Cause>
class BlockTime {
  public:
    BlockTime() = default;
    explicit BlockTime(Block& b) : b_(&b) {}
    Counter& busy() { return b_->busy; }
    const Counter& busy() const { return b_->busy; }
    Counter& stall(Cause c) { return b_->stalls[size_t(c)]; }
    const Counter& stall(Cause c) const { return b_->stalls[size_t(c)]; }
    const Block& block() const { return *b_; }
    Block& block() { return *b_; }

  private:
    Block* b_ = nullptr;
};

}  // namespace gpusim::gpu
