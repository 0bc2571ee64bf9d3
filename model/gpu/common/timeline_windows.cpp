#include "gpu/common/timeline_windows.hpp"

#include <algorithm>

namespace gpusim::gpu {

TimelineWindows::TimelineWindows(uint64_t interval_ticks, size_t max_windows,
                                 std::vector<uint64_t> counters_at_start, uint64_t start)
    : interval_(std::max<uint64_t>(1, interval_ticks)),
      max_(std::max<size_t>(2, max_windows)),
      last_(std::move(counters_at_start)),
      last_end_(start) {}

void TimelineWindows::close(uint64_t end, const std::vector<uint64_t>& counters,
                            const std::vector<double>& gauges) {
    Window w;
    w.start = last_end_;
    w.end = std::max(end, last_end_);
    w.delta.resize(counters.size());
    for (size_t i = 0; i < counters.size(); ++i) w.delta[i] = counters[i] - last_[i];
    w.gauge = gauges;
    w.samples = 1;
    last_ = counters;
    last_end_ = w.end;
    windows_.push_back(std::move(w));
    if (windows_.size() > max_) merge();
}

void TimelineWindows::merge() {
    std::vector<Window> out;
    out.reserve(windows_.size() / 2 + 1);
    for (size_t i = 0; i < windows_.size(); i += 2) {
        if (i + 1 == windows_.size()) {
            out.push_back(std::move(windows_[i]));
            break;
        }
        Window& a = windows_[i];
        const Window& b = windows_[i + 1];
        const double wa = double(a.samples), wb = double(b.samples);
        for (size_t k = 0; k < a.delta.size(); ++k) a.delta[k] += b.delta[k];
        for (size_t k = 0; k < a.gauge.size(); ++k)
            a.gauge[k] = (a.gauge[k] * wa + b.gauge[k] * wb) / (wa + wb);
        a.samples += b.samples;
        a.end = b.end;
        out.push_back(std::move(a));
    }
    windows_ = std::move(out);
    interval_ *= 2;
}

}  // namespace gpusim::gpu
