#pragma once

// Host threads for the functional core (`gpusim run --threads N`). A draw's
// vertex batches and fragment warps are independent pieces of work; the
// pool runs a set of them on its threads and the caller's, and the draw
// then consumes the results in their order, so that what it computes does
// not depend on how many threads ran it or which ran what.

#include <atomic>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace gpusim::func {

class WorkerPool {
  public:
    // `threads` workers in all: the caller and threads - 1 host threads.
    explicit WorkerPool(uint32_t threads);
    ~WorkerPool();
    WorkerPool(const WorkerPool&) = delete;
    WorkerPool& operator=(const WorkerPool&) = delete;

    uint32_t size() const { return uint32_t(threads_.size()) + 1; }
    // Runs fn(i, worker) once for every i in [0, n), worker < size() naming
    // the thread (0: the caller), and returns when all have run. Pieces are
    // handed out in order of i as threads come free. If pieces throw, the
    // exception of the lowest i is rethrown (the one a serial run meets).
    void run(size_t n, const std::function<void(size_t, uint32_t)>& fn);
    // The same in two halves: start() hands the pieces to the host threads
    // and returns at once, so the caller can do other work meanwhile;
    // wait() has the caller take the pieces left (as worker 0), returns
    // when all have run and rethrows as run() does. One run at a time: no
    // run() or start() until wait() has returned.
    void start(size_t n, std::function<void(size_t, uint32_t)> fn);
    void wait();

  private:
    void work(uint32_t worker);
    void drain(uint32_t worker);
    void begin(size_t n, const std::function<void(size_t, uint32_t)>& fn);

    std::vector<std::thread> threads_;
    std::mutex m_;
    std::condition_variable start_, done_;
    uint64_t generation_ = 0;
    bool stop_ = false;
    // The current run: its function, size, the next piece, and how many
    // host threads are still in it.
    const std::function<void(size_t, uint32_t)>* fn_ = nullptr;
    std::function<void(size_t, uint32_t)> started_;  // start()'s function
    size_t n_ = 0;
    std::atomic<size_t> next_{0};
    uint32_t busy_ = 0;
    size_t error_at_ = SIZE_MAX;
    std::exception_ptr error_;
};

// The host's hardware threads (at least 1): `--threads`' default.
uint32_t host_threads();

}  // namespace gpusim::func
