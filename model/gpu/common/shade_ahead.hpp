#pragma once

// The functional core working ahead of the timing model (`gpusim run
// --threads N` at the timing levels). The vertex fetch hands each vertex
// batch to host threads to shade as it starts fetching it, and the
// rasterizer each fragment warp it makes; the shader core that admits the
// batch or warp later in simulated time takes the result: its trace, and
// the vertices stored or the colours and depths. Meanwhile the simulation
// thread goes on charging earlier work. Work no helper has begun when a
// core needs it is shaded there and then, on the simulation thread.
//
// The queues are bounded: each helper has a ring of kRing warps, and a warp
// that finds every ring full is left for its core to shade. In practice the
// timing model's own queues bound the work ahead first: a warp is handed
// over when the rasterizer sends it to a core's input queue, and the
// rasterizer waits (in simulated time) while those are full.
//
// The ROP work can run ahead too. The timing model's ROP retires fragment
// warps in the order the rasterizer sent them, so a warp's functional ROP
// (its depth tests, blending and colour writes) has one place in one
// sequence, whatever the timing. Every warp sent joins that sequence (the
// chain); a helper that has shaded a warp runs the ROP of the warps at the
// chain's head whose draws allow it (DrawRun::rop_ahead_allowed: colour
// writes only) and that are shaded, one helper at a time. A warp of
// another draw holds the chain until the timing model's ROP reaches it and
// runs it on the simulation thread, as without threads; one whose ROP no
// helper has run by then is run there too. Either way each warp's ROP runs
// once, after every earlier warp's.
//
// Nothing here changes a result: a warp's shading reads only what the
// rasterizer captured with it and memory no draw in flight writes (draws
// that sample their own target shade at admission, as without threads); a
// vertex batch writes its own vertices of the store, whose storage clipping
// does not move (tessellated draws and geometry shaders, whose later
// stages read and grow what the vertex shader writes, shade at admission);
// each host thread has its own texture unit and counters in the draw
// (DrawRun's ShadeContext), summed when the draw ends. Handing over and
// taking back need no lock: a task is shaded by whoever moves it from
// Pending to Running, a helper or the simulation thread.

#include <array>
#include <atomic>
#include <cstdint>
#include <deque>
#include <exception>
#include <memory>
#include <thread>
#include <vector>

#include "isa/interpreter.hpp"

namespace gpusim::func {
class DrawRun;
struct FragmentWarp;
}  // namespace gpusim::func

namespace gpusim::gpu {

class ShadeAhead {
  public:
    // One fragment warp in the ROP chain, in the order the rasterizer sent them.
    struct RopLink {
        func::DrawRun* run = nullptr;
        func::FragmentWarp* warp = nullptr;
        bool ahead = false;               // a helper may run its ROP
        std::atomic<bool> shaded{false};  // (ahead) its shading is done
        std::atomic<bool> done{false};    // its ROP has run
        std::atomic<RopLink*> next{nullptr};
        std::vector<std::array<int32_t, 4>> pixels;  // (ahead) DrawRun::rop_ahead's
        std::exception_ptr error;
    };
    // A vertex batch or fragment warp handed over, and what shading it made.
    struct Task {
        enum State : uint8_t { Pending, Running, Done };
        std::atomic<uint8_t> state{Done};
        func::DrawRun* run = nullptr;
        func::FragmentWarp* warp = nullptr;  // or null: vertex batch `batch`
        size_t batch = 0;
        isa::WarpTrace trace;
        std::exception_ptr error;
        RopLink* link = nullptr;  // a fragment warp's place in the ROP chain
    };

    // What a warp's ROP did, for the timing model: the pixels written
    // (DrawRun::last_rop_pixels' form) and its late depth/stencil tests.
    struct RopResult {
        const std::vector<std::array<int32_t, 4>>* pixels = nullptr;
        uint64_t late_z_tests = 0;
    };

    // `threads`: host threads in all, the simulation thread included (so
    // threads - 1 helpers); `line_shift`: the texture L1's line size, for
    // the traces.
    ShadeAhead(uint32_t threads, uint32_t line_shift);
    ~ShadeAhead();
    ShadeAhead(const ShadeAhead&) = delete;
    ShadeAhead& operator=(const ShadeAhead&) = delete;

    // Hands `warp` of `run` over (its primitives captured here) and adds it
    // to the ROP chain; the task stays the caller's until take() returns it.
    Task* submit(func::DrawRun& run, func::FragmentWarp& warp);
    // Hands vertex batch `batch` of `run` over.
    Task* submit_vertices(func::DrawRun& run, size_t batch);
    // The task once shaded (here, if no helper has begun it); rethrows what
    // its shading threw. Give it back with recycle() once its trace is used.
    Task& take(Task* t);
    void recycle(Task* t);

    // Every fragment warp the rasterizer sends joins the ROP chain, in
    // order: through submit(), or here when its core is to shade it.
    void chain(func::DrawRun& run, func::FragmentWarp& warp);
    // The ROP of the chain's oldest warp the timing model has not retired
    // (`warp`: it, to check): runs it here unless a helper has. The result
    // holds until the next call.
    RopResult rop_next(const func::FragmentWarp& warp);

    // How the batches and warps were shaded (host-side figures: they vary from run to
    // run, and no simulated figure depends on them).
    struct Counts {
        uint64_t ahead = 0;      // by a helper before its core needed them
        uint64_t late = 0;       // by the simulation thread, when their core needed them
        uint64_t waited = 0;     // needed while a helper was still shading them
        uint64_t rop_ahead = 0;  // fragment warps whose ROP a helper ran
    };
    Counts counts() const;

  private:
    static constexpr size_t kRing = 256;
    Task* hand_over(func::DrawRun& run, func::FragmentWarp* warp, size_t batch, RopLink* link);
    RopLink* append(func::DrawRun& run, func::FragmentWarp& warp, bool ahead);
    // One helper's queue: the simulation thread writes `tail`, the helper `head`.
    struct Helper {
        std::array<Task*, kRing> ring{};
        alignas(64) std::atomic<uint64_t> head{0};
        alignas(64) std::atomic<uint64_t> tail{0};
        std::atomic<bool> sleeping{false};
        std::atomic<uint32_t> wake{0};
        std::atomic<uint64_t> shaded{0};
        std::thread thread;
    };
    void work(Helper& h, uint32_t worker);
    bool claim(Task& t);
    void shade(Task& t, uint32_t worker);
    // Runs the ROP of the chain's ready warps from its head (a helper: only
    // if no other thread is; returns at once if one is).
    void advance_rop();
    void run_rop(RopLink& l);
    void lock_rop();
    void unlock_rop() { rop_lock_.store(false, std::memory_order_release); }

    const uint32_t threads_;
    const uint32_t line_shift_;
    std::vector<std::unique_ptr<Helper>> helpers_;
    size_t next_helper_ = 0;
    std::atomic<bool> stop_{false};
    std::vector<std::unique_ptr<Task>> all_;
    std::vector<Task*> free_;  // the simulation thread's alone
    uint64_t late_ = 0, waited_ = 0;

    // The ROP chain. `rop_cursor_` is the last warp whose ROP has run (at
    // first a link standing for none), touched only under `rop_lock_`; a
    // link is reused once the timing model has retired the warp after it,
    // when no thread can still be reading its `next`.
    std::atomic<bool> rop_lock_{false};
    RopLink* rop_cursor_ = nullptr;
    std::atomic<uint64_t> rop_ahead_{0};
    // The simulation thread's alone: links sent and not yet retired, oldest
    // first, after the last one retired (or the first link); free links.
    std::deque<RopLink*> chain_;
    RopLink* retired_ = nullptr;
    RopLink* tail_ = nullptr;
    std::vector<std::unique_ptr<RopLink>> links_;
    std::vector<RopLink*> free_links_;
};

}  // namespace gpusim::gpu
