#pragma once

// The timing layer's common parts: simulated time in femtoseconds (the
// SystemC time resolution the GPU sets), clock domains, the event queue
// that delivers memory responses, and the context every block shares
// (clocks, events, the statistics registry, the first error).

#include <systemc>

#include <cstdint>
#include <deque>
#include <exception>
#include <functional>
#include <queue>
#include <string>
#include <vector>

#include "gcs/packets.hpp"
#include "gpu/common/stats.hpp"

namespace gpusim::func {
struct FragmentWarp;
}

namespace gpusim::gpu {

class ShadeAhead;

// Fragment warps for reuse, their vectors keeping their storage: the
// rasterizer takes one, the ROP gives it back (the simulation thread's alone).
class FragmentWarpPool {
  public:
    FragmentWarpPool() = default;
    ~FragmentWarpPool();
    FragmentWarpPool(const FragmentWarpPool&) = delete;
    FragmentWarpPool& operator=(const FragmentWarpPool&) = delete;
    func::FragmentWarp* take();
    void give_back(func::FragmentWarp* w) { free_.push_back(w); }

  private:
    std::vector<func::FragmentWarp*> all_, free_;
};

using Tick = uint64_t;  // femtoseconds
inline constexpr Tick kNeverTick = ~Tick(0);

inline Tick now_tick() {
    return sc_core::sc_time_stamp().value();
}
inline sc_core::sc_time to_time(Tick t) {
    return sc_core::sc_time::from_value(t);
}
// An observer of simulated time (the timeline): called from the model's own
// processes when they wait or deliver events, once time has reached `next`.
// It adds no process and no event of its own, so the model's scheduling,
// and its results, are the same with it or without (one simulation per
// process, so one observer).
struct TimeObserver {
    Tick next = kNeverTick;
    void (*fn)(void*) = nullptr;
    void* arg = nullptr;
};
inline TimeObserver time_observer;
inline void observe_time() {
    if (now_tick() >= time_observer.next) time_observer.fn(time_observer.arg);
}

// Waits (in an SC_THREAD) until simulated time `t`, if it is in the future.
inline void wait_until(Tick t) {
    observe_time();
    const Tick n = now_tick();
    if (t > n) sc_core::wait(to_time(t - n));
}

// A clock: cycles of `period` femtoseconds from time zero.
struct Clock {
    std::string name;
    Tick period = 1000000;                                  // 1 GHz
    uint64_t cycle_of(Tick t) const { return t / period; }  // the cycle under way at t
    uint64_t cycle_at_or_after(Tick t) const { return (t + period - 1) / period; }
    Tick tick_of(uint64_t cycle) const { return cycle * period; }
    Tick edge_at_or_after(Tick t) const { return tick_of(cycle_at_or_after(t)); }
    static Clock from_mhz(const std::string& name, double mhz) {
        return {name, Tick(1e9 / mhz + 0.5)};
    }
    static Clock from_ps(const std::string& name, double ps) {
        return {name, Tick(ps * 1000.0 + 0.5)};
    }
};

// A receiver of timed callbacks from the event queue (memory responses).
class MemSink {
  public:
    virtual ~MemSink() = default;
    // The request tagged `tag` completed at time `at` (now).
    virtual void mem_response(uint64_t tag, Tick at) = 0;
};

// Calls sinks back at given times, in time order, then in the order they
// were scheduled (so runs are deterministic).
class EventQueue : public sc_core::sc_module {
  public:
    explicit EventQueue(sc_core::sc_module_name n);
    void at(Tick t, MemSink* s, uint64_t tag);
    size_t pending() const { return heap_.size(); }

  private:
    struct Item {
        Tick t;
        uint64_t seq;
        MemSink* sink;
        uint64_t tag;
        bool operator>(const Item& o) const { return t != o.t ? t > o.t : seq > o.seq; }
    };
    void fire();
    std::priority_queue<Item, std::vector<Item>, std::greater<Item>> heap_;
    uint64_t seq_ = 0;
    sc_core::sc_event ev_;
};

// What every module shares: clocks, the event queue, statistics, the first
// error a process raised, and the timeline's batch spans.
// The timeline's finest detail: a span per batch of work a block charged
// (vertex batches, primitive batches, fragment warps at the ROP, texture
// instructions, command packets and copies), and warp lifetimes on the
// cores. Recorded only when asked for, up to a bound.
struct BatchSpans {
    struct Span {
        const Block* block;
        Tick start, end;
        uint64_t cycles;  // busy cycles charged (0 for a warp's lifetime)
        uint64_t id;      // a warp's id on its core (lifetimes overlap)
    };
    bool on = false;
    size_t max = 0;
    bool truncated = false;
    std::vector<Span> spans;
    void add(const Block* b, Tick start, Tick end, uint64_t cycles, uint64_t id = 0) {
        if (spans.size() >= max) {
            truncated = true;
            return;
        }
        spans.push_back({b, start, end, cycles, id});
    }
};

// Busy cycles charged to one draw, per block (by Block::id): with draws
// overlapping in the pipe, a block's busy time over a draw's span is partly
// other draws'; what each block did for the draw is counted here.
using DrawBusy = std::vector<uint64_t>;

struct Context {
    Clock core, mem;
    BatchSpans batches;
    // Charges `cycles` of busy time to a block for work starting at `start`,
    // done for a draw when `draw` is given (the block then counts per draw).
    void busy(Block& b, Tick start, uint64_t cycles, DrawBusy* draw = nullptr);
    template <typename Cause>
    void busy(BlockTime<Cause>& b, Tick start, uint64_t cycles, DrawBusy* draw = nullptr) {
        busy(b.block(), start, cycles, draw);
    }
    // Counts `cycles` of the block's busy time as the draw's (the shader
    // cores call it every cycle they issue: inline).
    static void charge(DrawBusy& draw, Block& b, uint64_t cycles) {
        b.per_draw = true;
        if (draw.size() <= b.id) draw.resize(b.id + 1, 0);
        draw[b.id] += cycles;
    }
    EventQueue* events = nullptr;
    // Host threads shading vertex batches and fragment warps ahead
    // (`--threads` above 1), or null.
    ShadeAhead* shade = nullptr;
    FragmentWarpPool warps;
    Stats stats;
    // Texture traffic by texel format, indexed by gcs::Format ("texture.format.NAME.*"),
    // shared by the texture units, their L1s and the memory controller;
    // declared only for the formats the trace samples (every snapshot holds
    // every declared statistic).
    struct TextureFormatCounters {
        Counter texels, lines, l1_misses, l2_bytes, dram_bytes;
    };
    std::vector<TextureFormatCounters> texture_formats;
    void declare_texture_formats(const std::vector<bool>& used);
    // Format `f`'s counters, or nullptr (no format, or one not declared).
    TextureFormatCounters* texture_format(uint8_t f) {
        return f < texture_formats.size() && texture_formats[f].texels.declared()
                   ? &texture_formats[f]
                   : nullptr;
    }
    std::deque<Block> blocks;  // in the order they were built
    std::exception_ptr error;

    // A block's busy and stall counters ("NAME.busy", "NAME.stall.CAUSE"),
    // its causes those of `Cause`; `group` (default: its name) for the report.
    template <typename Cause>
    BlockTime<Cause> block(const std::string& name, const Clock& clk, const std::string& what,
                           const std::string& group = "", bool cache = false) {
        static const std::vector<std::string> causes =
            stall_names_of(StallTraits<Cause>::kEnumerators);
        Block& b = add_block(name, clk, what, causes);
        b.group = group.empty() ? name : group;
        b.cache = cache;
        return BlockTime<Cause>(b);
    }
    Block& add_block(const std::string& name, const Clock& clk, const std::string& what,
                     const std::vector<std::string>& causes);
    // Runs a process body, turning an exception into a stopped simulation
    // with the error kept for the caller.
    template <typename Fn>
    void guard(Fn&& fn) {
        try {
            fn();
        } catch (...) {
            if (!error) error = std::current_exception();
            sc_core::sc_stop();
        }
    }
};

}  // namespace gpusim::gpu
