#include "func/workers.hpp"

#include "common/error.hpp"

namespace gpusim::func {

uint32_t host_threads() {
    const unsigned n = std::thread::hardware_concurrency();
    return n ? n : 1;
}

WorkerPool::WorkerPool(uint32_t threads) {
    if (threads == 0 || threads > 1024) fail("--threads {}: expected 1 to 1024 threads", threads);
    threads_.reserve(threads - 1);
    for (uint32_t t = 1; t < threads; ++t) threads_.emplace_back([this, t] { work(t); });
}

WorkerPool::~WorkerPool() {
    {
        std::lock_guard<std::mutex> l(m_);
        stop_ = true;
    }
    start_.notify_all();
    for (auto& t : threads_) t.join();
}

// Takes pieces until none are left. Called with m_ unlocked.
void WorkerPool::drain(uint32_t worker) {
    for (;;) {
        // Handed out without the lock: the pieces are often small (a
        // fragment warp), and two threads taking turns at a mutex per
        // piece showed as 2% of a 1080p run.
        const size_t i = next_.fetch_add(1, std::memory_order_relaxed);
        if (i >= n_) return;
        try {
            (*fn_)(i, worker);
        } catch (...) {
            std::lock_guard<std::mutex> l(m_);
            if (i < error_at_) {
                error_at_ = i;
                error_ = std::current_exception();
            }
        }
    }
}

void WorkerPool::work(uint32_t worker) {
    uint64_t seen = 0;
    for (;;) {
        {
            std::unique_lock<std::mutex> l(m_);
            start_.wait(l, [&] { return stop_ || generation_ != seen; });
            if (stop_) return;
            seen = generation_;
        }
        drain(worker);
        {
            std::lock_guard<std::mutex> l(m_);
            if (--busy_ == 0) done_.notify_one();
        }
    }
}

void WorkerPool::run(size_t n, const std::function<void(size_t, uint32_t)>& fn) {
    if (threads_.empty() || n <= 1) {
        for (size_t i = 0; i < n; ++i) fn(i, 0);
        return;
    }
    begin(n, fn);
    wait();
}

void WorkerPool::start(size_t n, std::function<void(size_t, uint32_t)> fn) {
    started_ = std::move(fn);
    begin(n, started_);
}

void WorkerPool::begin(size_t n, const std::function<void(size_t, uint32_t)>& fn) {
    {
        std::lock_guard<std::mutex> l(m_);
        fn_ = &fn;
        n_ = n;
        next_.store(0, std::memory_order_relaxed);
        busy_ = uint32_t(threads_.size());
        error_at_ = SIZE_MAX;
        error_ = nullptr;
        ++generation_;
    }
    if (!threads_.empty()) start_.notify_all();
}

void WorkerPool::wait() {
    drain(0);
    std::exception_ptr e;
    {
        std::unique_lock<std::mutex> l(m_);
        done_.wait(l, [&] { return busy_ == 0; });
        fn_ = nullptr;
        e = error_;
        error_ = nullptr;
    }
    started_ = nullptr;
    if (e) std::rethrow_exception(e);
}

}  // namespace gpusim::func
