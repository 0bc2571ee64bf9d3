#pragma once

// Records numbered from zero in the order they were made (a run's draws),
// of which the oldest can be let go once nothing will read them again (a
// report that writes each frame when it is done): the numbering stays, and
// memory holds only the records not yet released.

#include <cstddef>
#include <deque>

#include "common/error.hpp"

namespace gpusim {

template <typename T>
class RecordLog {
  public:
    using const_iterator = typename std::deque<T>::const_iterator;

    void push_back(T&& t) { live_.push_back(std::move(t)); }
    template <typename... A>
    T& emplace_back(A&&... a) {
        return live_.emplace_back(std::forward<A>(a)...);
    }
    // Every record made, released or not.
    size_t size() const { return released_ + live_.size(); }
    bool empty() const { return size() == 0; }
    // The first record still held.
    size_t released() const { return released_; }

    T& operator[](size_t i) { return live_[at(i)]; }
    const T& operator[](size_t i) const { return live_[at(i)]; }
    T& back() { return live_.back(); }
    const T& back() const { return live_.back(); }
    // The records still held, oldest first.
    const_iterator begin() const { return live_.begin(); }
    const_iterator end() const { return live_.end(); }

    // Lets go of every record before number `n`.
    void release_before(size_t n) {
        while (released_ < n && !live_.empty()) {
            live_.pop_front();
            ++released_;
        }
    }

  private:
    size_t at(size_t i) const {
        if (i < released_ || i >= size())
            fail("record {} read after it was released (records {} to {} are held)", i, released_,
                 size());
        return i - released_;
    }
    std::deque<T> live_;
    size_t released_ = 0;
};

}  // namespace gpusim
