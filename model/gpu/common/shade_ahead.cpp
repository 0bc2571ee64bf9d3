#include "gpu/common/shade_ahead.hpp"

#include "func/pipeline.hpp"

namespace gpusim::gpu {

namespace {
inline void cpu_relax() {
#if defined(__x86_64__) || defined(__i386__)
    __builtin_ia32_pause();
#endif
}
}  // namespace

ShadeAhead::ShadeAhead(uint32_t threads, uint32_t line_shift)
    : threads_(threads < 1 ? 1 : threads), line_shift_(line_shift) {
    for (uint32_t k = 1; k < threads_; ++k) helpers_.push_back(std::make_unique<Helper>());
    for (uint32_t k = 1; k < threads_; ++k) {
        Helper& h = *helpers_[k - 1];
        h.thread = std::thread([this, &h, k] { work(h, k); });
    }
}

ShadeAhead::~ShadeAhead() {
    stop_.store(true, std::memory_order_seq_cst);
    for (auto& h : helpers_) {
        h->wake.fetch_add(1, std::memory_order_seq_cst);
        h->wake.notify_one();
    }
    for (auto& h : helpers_) h->thread.join();
}

ShadeAhead::Task* ShadeAhead::submit(func::DrawRun& run, func::FragmentWarp& warp) {
    run.capture_primitives(warp);
    return hand_over(run, &warp, 0);
}

ShadeAhead::Task* ShadeAhead::submit_vertices(func::DrawRun& run, size_t batch) {
    return hand_over(run, nullptr, batch);
}

ShadeAhead::Task* ShadeAhead::hand_over(func::DrawRun& run, func::FragmentWarp* warp,
                                        size_t batch) {
    // Worker k shades with the draw's ShadeContext k (0: this thread's).
    run.prepare_workers(threads_, false);
    Task* t;
    if (free_.empty()) {
        all_.push_back(std::make_unique<Task>());
        t = all_.back().get();
    } else {
        t = free_.back();
        free_.pop_back();
    }
    t->run = &run;
    t->warp = warp;
    t->batch = batch;
    t->trace.clear();
    t->trace.line_shift = line_shift_;
    t->error = nullptr;
    t->state.store(Task::Pending, std::memory_order_release);
    // Dealt out in turn; a full ring passes it to the next, and with every
    // ring full it waits for its core.
    for (size_t tries = 0; tries < helpers_.size(); ++tries) {
        Helper& h = *helpers_[next_helper_];
        next_helper_ = (next_helper_ + 1) % helpers_.size();
        const uint64_t tail = h.tail.load(std::memory_order_relaxed);
        if (tail - h.head.load(std::memory_order_acquire) >= kRing) continue;
        h.ring[tail % kRing] = t;
        h.tail.store(tail + 1, std::memory_order_seq_cst);
        // A wake-up is a system call, about as long as shading a warp:
        // only for a helper that went to sleep.
        if (h.sleeping.load(std::memory_order_seq_cst)) {
            h.wake.fetch_add(1, std::memory_order_seq_cst);
            h.wake.notify_one();
        }
        break;
    }
    return t;
}

bool ShadeAhead::claim(Task& t) {
    uint8_t pending = Task::Pending;
    return t.state.compare_exchange_strong(pending, Task::Running, std::memory_order_acq_rel);
}

void ShadeAhead::shade(Task& t, uint32_t worker) {
    try {
        if (t.warp)
            t.run->shade_fragments(*t.warp, &t.trace, worker);
        else
            t.run->shade_vertices(t.batch, &t.trace, worker);
    } catch (...) {
        t.error = std::current_exception();
    }
    t.state.store(Task::Done, std::memory_order_release);
}

void ShadeAhead::work(Helper& h, uint32_t worker) {
    uint64_t head = h.head.load(std::memory_order_relaxed);
    int idle = 0;
    while (!stop_.load(std::memory_order_acquire)) {
        if (head != h.tail.load(std::memory_order_acquire)) {
            Task* t = h.ring[head % kRing];
            h.head.store(++head, std::memory_order_release);
            // A task the simulation thread took first (or a recycled
            // task's older entry, already shaded) is skipped.
            if (claim(*t)) {
                shade(*t, worker);
                h.shaded.fetch_add(1, std::memory_order_relaxed);
            }
            idle = 0;
            continue;
        }
        // Look again for a while before sleeping: the rasterizer hands
        // warps over much faster than a sleeping thread wakes.
        if (++idle < 256) {
            cpu_relax();
            continue;
        }
        if (idle < 512) {
            std::this_thread::yield();
            continue;
        }
        const uint32_t seen = h.wake.load(std::memory_order_seq_cst);
        h.sleeping.store(true, std::memory_order_seq_cst);
        if (head == h.tail.load(std::memory_order_seq_cst) &&
            !stop_.load(std::memory_order_seq_cst))
            h.wake.wait(seen, std::memory_order_seq_cst);
        h.sleeping.store(false, std::memory_order_seq_cst);
        idle = 0;
    }
}

ShadeAhead::Task& ShadeAhead::take(Task* t) {
    if (claim(*t)) {
        // No helper has begun it: shade it here.
        shade(*t, 0);
        ++late_;
    } else if (t->state.load(std::memory_order_acquire) != Task::Done) {
        ++waited_;
        for (int spin = 0; t->state.load(std::memory_order_acquire) != Task::Done; ++spin) {
            if (spin < 256)
                cpu_relax();
            else
                std::this_thread::yield();
        }
    }
    if (t->error) {
        std::exception_ptr e = t->error;
        recycle(t);
        std::rethrow_exception(e);
    }
    return *t;
}

void ShadeAhead::recycle(Task* t) {
    t->run = nullptr;
    t->warp = nullptr;
    free_.push_back(t);
}

ShadeAhead::Counts ShadeAhead::counts() const {
    Counts c;
    for (const auto& h : helpers_) c.ahead += h->shaded.load(std::memory_order_relaxed);
    c.late = late_;
    c.waited = waited_;
    return c;
}

}  // namespace gpusim::gpu
