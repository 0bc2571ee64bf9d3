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
    // A vertex batch or fragment warp handed over, and what shading it made.
    struct Task {
        enum State : uint8_t { Pending, Running, Done };
        std::atomic<uint8_t> state{Done};
        func::DrawRun* run = nullptr;
        func::FragmentWarp* warp = nullptr;  // or null: vertex batch `batch`
        size_t batch = 0;
        isa::WarpTrace trace;
        std::exception_ptr error;
    };

    // `threads`: host threads in all, the simulation thread included (so
    // threads - 1 helpers); `line_shift`: the texture L1's line size, for
    // the traces.
    ShadeAhead(uint32_t threads, uint32_t line_shift);
    ~ShadeAhead();
    ShadeAhead(const ShadeAhead&) = delete;
    ShadeAhead& operator=(const ShadeAhead&) = delete;

    // Hands `warp` of `run` over (its primitives captured here); the task
    // stays the caller's until take() returns it.
    Task* submit(func::DrawRun& run, func::FragmentWarp& warp);
    // Hands vertex batch `batch` of `run` over.
    Task* submit_vertices(func::DrawRun& run, size_t batch);
    // The task once shaded (here, if no helper has begun it); rethrows what
    // its shading threw. Give it back with recycle() once its trace is used.
    Task& take(Task* t);
    void recycle(Task* t);

    // How the batches and warps were shaded (host-side figures: they vary from run to
    // run, and no simulated figure depends on them).
    struct Counts {
        uint64_t ahead = 0;   // by a helper before its core needed them
        uint64_t late = 0;    // by the simulation thread, when their core needed them
        uint64_t waited = 0;  // needed while a helper was still shading them
    };
    Counts counts() const;

  private:
    static constexpr size_t kRing = 256;
    Task* hand_over(func::DrawRun& run, func::FragmentWarp* warp, size_t batch);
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

    const uint32_t threads_;
    const uint32_t line_shift_;
    std::vector<std::unique_ptr<Helper>> helpers_;
    size_t next_helper_ = 0;
    std::atomic<bool> stop_{false};
    std::vector<std::unique_ptr<Task>> all_;
    std::vector<Task*> free_;  // the simulation thread's alone
    uint64_t late_ = 0, waited_ = 0;
};

}  // namespace gpusim::gpu
