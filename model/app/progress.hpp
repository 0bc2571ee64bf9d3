#pragma once

// A progress line on stderr, rewritten in place: shown only when stderr is a
// terminal and the command was not asked to be quiet, and redrawn at most
// five times a second.

#include <unistd.h>

#include <fmt/core.h>

#include <chrono>
#include <cstdio>
#include <string>

namespace gpusim::app {

class Progress {
  public:
    explicit Progress(bool quiet) : on_(!quiet && ::isatty(2)) {}
    ~Progress() { done(); }
    bool enabled() const { return on_; }
    void show(const std::string& line, bool force = false) {
        if (!on_) return;
        const auto now = std::chrono::steady_clock::now();
        if (!force && shown_ && now - last_ < std::chrono::milliseconds(200)) return;
        last_ = now;
        shown_ = true;
        fmt::print(stderr, "\r{}\x1b[K", line);
        std::fflush(stderr);
    }
    void done() {
        if (on_ && shown_) fmt::print(stderr, "\n");
        shown_ = false;
    }
    static std::string duration(double s) {
        if (s < 60) return fmt::format("{:.0f}s", s);
        if (s < 3600) return fmt::format("{}m{:02}s", int(s / 60), int(s) % 60);
        return fmt::format("{}h{:02}m", int(s / 3600), int(s / 60) % 60);
    }

  private:
    bool on_;
    bool shown_ = false;
    std::chrono::steady_clock::time_point last_{};
};

}  // namespace gpusim::app
