#pragma once

// The middle tier of tests: one block of the timing model built alone,
// against stub neighbours bound to its ports, with the simulated time at
// which things happen asserted. Each test starts a fresh SystemC kernel, so
// several tests (and several simulations in one test) can run in one process.

#include <gtest/gtest.h>

#include <systemc>

#include <functional>
#include <memory>
#include <vector>

#include "gpu/common/sim.hpp"
#include "gpu/protocol.hpp"

namespace gpusim::test {

// A fresh kernel: no modules, time zero, femtosecond resolution.
inline void fresh_kernel() {
    sc_core::sc_curr_simcontext = new sc_core::sc_simcontext;
    sc_core::sc_default_global_context = sc_core::sc_curr_simcontext;
    sc_core::sc_report_handler::set_actions(sc_core::SC_INFO, sc_core::SC_DO_NOTHING);
    sc_core::sc_set_time_resolution(1, sc_core::SC_FS);
}

// What every block takes: a context with a 1 GHz core clock (1000 ps a
// cycle), a memory clock and the event queue.
struct Bench {
    gpu::Context ctx;
    std::unique_ptr<gpu::EventQueue> events;
    Bench() {
        fresh_kernel();
        ctx.core = gpu::Clock::from_mhz("core", 1000);
        ctx.mem = gpu::Clock::from_mhz("memory", 1000);
        events = std::make_unique<gpu::EventQueue>("events");
        ctx.events = events.get();
    }
    ~Bench() {
        if (ctx.error) ADD_FAILURE() << "a block's process failed";
    }
    uint64_t cycle(gpu::Tick t) const { return ctx.core.cycle_of(t); }
    gpu::Tick at(uint64_t cycle) const { return ctx.core.tick_of(cycle); }
    void run() {
        sc_core::sc_start();
        if (ctx.error) std::rethrow_exception(ctx.error);
    }
};

// A process of the test's own: `body` runs in an SC_THREAD.
class Script : public sc_core::sc_module {
  public:
    Script(sc_core::sc_module_name n, gpu::Context& ctx, std::function<void()> body)
        : sc_module(n), ctx_(ctx), body_(std::move(body)) {
        SC_HAS_PROCESS(Script);
        SC_THREAD(run);
    }

  private:
    void run() { ctx_.guard(body_); }
    gpu::Context& ctx_;
    std::function<void()> body_;
};

// A memory below a block: answers every read `latency` core cycles after
// it is asked (writes are posted), and records what it was asked.
class StubMemory : public gpu::MemTarget {
  public:
    StubMemory(gpu::Context& ctx, uint64_t latency) : ctx_(ctx), latency_(latency) {}
    gpu::Tick request(const gpu::MemRequest& r, gpu::Tick at) override {
        asked.push_back({r.line, r.write, at});
        if (r.write) return at;
        const gpu::Tick done = at + latency_ * ctx_.core.period;
        if (r.sink) ctx_.events->at(done, r.sink, r.tag);
        return gpu::kNeverTick;
    }
    struct Asked {
        uint64_t line;
        bool write;
        gpu::Tick at;
    };
    std::vector<Asked> asked;

  private:
    gpu::Context& ctx_;
    uint64_t latency_;
};

// Records when each response arrives, by tag.
struct Responses : gpu::MemSink {
    std::vector<std::pair<uint64_t, gpu::Tick>> got;
    void mem_response(uint64_t tag, gpu::Tick at) override { got.push_back({tag, at}); }
};

// Records the progress messages a block sends, with their times.
struct ProgressLog : gpu::ProgressListener {
    struct Entry {
        gpu::DrawProgress p;
        gpu::Tick at;
    };
    std::vector<Entry> got;
    std::function<void(const gpu::DrawProgress&)> also;
    void write(const gpu::DrawProgress& p) override {
        got.push_back({p, gpu::now_tick()});
        if (also) also(p);
    }
};

}  // namespace gpusim::test
