#include "gpu/common/shade_ahead.hpp"

#include <stdexcept>

#include "func/pipeline.hpp"

namespace gpusim::gpu {

namespace {
inline void cpu_relax() {
#if defined(__x86_64__) || defined(__i386__)
    __builtin_ia32_pause();
#endif
}

// A free object of a pool (`all` owns them; `free` lists those not in use),
// or a new one.
template <typename T>
T* from_pool(std::vector<std::unique_ptr<T>>& all, std::vector<T*>& free) {
    if (free.empty()) {
        all.push_back(std::make_unique<T>());
        return all.back().get();
    }
    T* t = free.back();
    free.pop_back();
    return t;
}
}  // namespace

ShadeAhead::ShadeAhead(uint32_t threads, uint32_t line_shift)
    : threads_(threads < 1 ? 1 : threads), line_shift_(line_shift) {
    // The chain starts after a link standing for no warp, its ROP "done".
    links_.push_back(std::make_unique<RopLink>());
    rop_cursor_ = retired_ = tail_ = links_.back().get();
    rop_cursor_->done.store(true, std::memory_order_relaxed);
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
    const bool ahead = run.rop_ahead_allowed();
    if (ahead) run.prepare_rop_ahead();
    return hand_over(run, &warp, 0, append(run, warp, ahead));
}

void ShadeAhead::chain(func::DrawRun& run, func::FragmentWarp& warp) {
    append(run, warp, false);
}

ShadeAhead::RopLink* ShadeAhead::append(func::DrawRun& run, func::FragmentWarp& warp, bool ahead) {
    RopLink* l = from_pool(links_, free_links_);
    l->run = &run;
    l->warp = &warp;
    l->ahead = ahead;
    l->shaded.store(false, std::memory_order_relaxed);
    l->done.store(false, std::memory_order_relaxed);
    l->next.store(nullptr, std::memory_order_relaxed);
    l->pixels.clear();
    l->error = nullptr;
    // Published: a helper at the chain's end may follow it from here on.
    tail_->next.store(l, std::memory_order_release);
    tail_ = l;
    chain_.push_back(l);
    return l;
}

ShadeAhead::Task* ShadeAhead::submit_vertices(func::DrawRun& run, size_t batch) {
    return hand_over(run, nullptr, batch, nullptr);
}

ShadeAhead::Task* ShadeAhead::hand_over(func::DrawRun& run, func::FragmentWarp* warp, size_t batch,
                                        RopLink* link) {
    // Worker k shades with the draw's ShadeContext k (0: this thread's).
    run.prepare_workers(threads_, false);
    Task* t = from_pool(all_, free_);
    t->run = &run;
    t->warp = warp;
    t->batch = batch;
    t->trace.clear();
    t->trace.line_shift = line_shift_;
    t->error = nullptr;
    t->link = link;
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
    // Its ROP may run once it is shaded (not if shading failed: the
    // simulation thread rethrows that when its core takes it).
    if (t.link && !t.error) t.link->shaded.store(true, std::memory_order_release);
    t.state.store(Task::Done, std::memory_order_release);
}

void ShadeAhead::run_rop(RopLink& l) {
    try {
        l.run->rop_ahead(*l.warp, l.pixels);
    } catch (...) {
        l.error = std::current_exception();
    }
    l.done.store(true, std::memory_order_release);
}

void ShadeAhead::lock_rop() {
    for (int spin = 0; rop_lock_.exchange(true, std::memory_order_acquire); ++spin) {
        if (spin < 256)
            cpu_relax();
        else
            std::this_thread::yield();
    }
}

void ShadeAhead::advance_rop() {
    if (rop_lock_.load(std::memory_order_relaxed) ||
        rop_lock_.exchange(true, std::memory_order_acquire))
        return;
    // From the last warp whose ROP ran, while the next is shaded and its
    // draw lets a helper run it. Once a link's ROP is done the simulation
    // thread may retire it and reuse the link before it: that one is not
    // read again.
    RopLink* c = rop_cursor_;
    for (RopLink* n; (n = c->next.load(std::memory_order_acquire)) && n->ahead &&
                     n->shaded.load(std::memory_order_acquire);
         c = n) {
        run_rop(*n);
        rop_cursor_ = n;
        rop_ahead_.fetch_add(1, std::memory_order_relaxed);
    }
    unlock_rop();
}

ShadeAhead::RopResult ShadeAhead::rop_next(const func::FragmentWarp& warp) {
    if (chain_.empty() || chain_.front()->warp != &warp)
        throw std::logic_error("the ROP retired a fragment warp out of the rasterizer's order");
    RopLink* l = chain_.front();
    chain_.pop_front();
    RopResult r;
    if (!l->ahead) {
        // The chain waited here: every earlier warp's ROP has run. This one
        // runs here, as without threads.
        func::DrawRun& run = *l->run;
        const uint64_t late0 = run.counters().late_z_tests;
        run.rop(warp);
        r = {&run.last_rop_pixels(), run.counters().late_z_tests - late0};
        lock_rop();
        l->done.store(true, std::memory_order_relaxed);
        rop_cursor_ = l;
        unlock_rop();
    } else {
        if (!l->done.load(std::memory_order_acquire)) {
            // No helper has run it (its shading finished on this thread, or
            // they were busy): run it here, after every earlier one.
            lock_rop();
            if (!l->done.load(std::memory_order_relaxed)) {
                run_rop(*l);
                rop_cursor_ = l;
            }
            unlock_rop();
        }
        if (l->error) std::rethrow_exception(l->error);
        r = {&l->pixels, 0};
    }
    // No thread reads the link before this one any more.
    free_links_.push_back(retired_);
    retired_ = l;
    return r;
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
                advance_rop();
            }
            idle = 0;
            continue;
        }
        // Nothing to shade: ROP work the chain may have become ready for.
        if (idle == 0) advance_rop();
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
    c.rop_ahead = rop_ahead_.load(std::memory_order_relaxed);
    return c;
}

}  // namespace gpusim::gpu
