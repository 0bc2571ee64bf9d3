#pragma once

// Jobs run one after another, in the order given, on a host thread of their
// own, so that writing output (PNG frames, report entries) does not hold up
// the simulation; with `background` false each runs at once on the caller's
// thread. Their effects are the same either way. At most `queue` jobs wait
// (run() then waits for the oldest to be done). finish() (or the destructor)
// waits for every job; finish() rethrows the first error a job met, and a
// job after a failed one is not run.

#include <condition_variable>
#include <deque>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>
#include <utility>

namespace gpusim {

class Background {
  public:
    Background(bool background, size_t queue) : limit_(queue) {
        if (background) thread_ = std::thread([this] { work(); });
    }
    ~Background() {
        if (!thread_.joinable()) return;
        {
            std::lock_guard<std::mutex> lock(m_);
            stop_ = true;
        }
        more_.notify_all();
        thread_.join();
    }
    Background(const Background&) = delete;
    Background& operator=(const Background&) = delete;

    void run(std::function<void()> job) {
        if (!thread_.joinable()) return job();
        std::unique_lock<std::mutex> lock(m_);
        room_.wait(lock, [&] { return jobs_.size() < limit_; });
        jobs_.push_back(std::move(job));
        lock.unlock();
        more_.notify_one();
    }
    void finish() {
        if (!thread_.joinable()) return;
        std::unique_lock<std::mutex> lock(m_);
        room_.wait(lock, [&] { return jobs_.empty() && !busy_; });
        if (error_) std::rethrow_exception(std::exchange(error_, nullptr));
    }

  private:
    void work() {
        std::unique_lock<std::mutex> lock(m_);
        for (;;) {
            more_.wait(lock, [&] { return stop_ || !jobs_.empty(); });
            if (jobs_.empty()) return;
            std::function<void()> job = std::move(jobs_.front());
            jobs_.pop_front();
            const bool skip = error_ != nullptr;
            busy_ = true;
            lock.unlock();
            std::exception_ptr e;
            if (!skip) try {
                    job();
                } catch (...) {
                    e = std::current_exception();
                }
            job = nullptr;  // what it held is let go on this thread
            lock.lock();
            busy_ = false;
            if (e && !error_) error_ = e;
            room_.notify_all();
        }
    }

    const size_t limit_;
    std::mutex m_;
    std::condition_variable more_, room_;
    std::deque<std::function<void()>> jobs_;
    bool stop_ = false, busy_ = false;
    std::exception_ptr error_;
    std::thread thread_;
};

}  // namespace gpusim
