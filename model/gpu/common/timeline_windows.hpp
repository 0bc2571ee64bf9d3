#pragma once

// The timeline's windows (plain C++): the simulation is cut into windows of
// a fixed number of core cycles; each window keeps the growth of chosen
// counters (busy cycles per block, DRAM bytes per channel) and the mean of
// sampled gauges (queue occupancy, resident warps). Past a bound on their
// number, neighbouring windows merge in pairs and the width doubles, so a
// long run's timeline stays the same size while every counter's sum over the
// windows stays exact.

#include <cstddef>
#include <cstdint>
#include <vector>

namespace gpusim::gpu {

class TimelineWindows {
  public:
    struct Window {
        uint64_t start = 0, end = 0;  // ticks
        std::vector<uint64_t> delta;  // per counter: growth over the window
        std::vector<double> gauge;    // per gauge: mean of the samples in the window
        uint32_t samples = 0;
    };

    TimelineWindows(uint64_t interval_ticks, size_t max_windows,
                    std::vector<uint64_t> counters_at_start, uint64_t start);

    // Closes the window ending at `end`: counters are their absolute values.
    void close(uint64_t end, const std::vector<uint64_t>& counters,
               const std::vector<double>& gauges);
    uint64_t interval() const { return interval_; }
    const std::vector<Window>& windows() const { return windows_; }

  private:
    void merge();
    uint64_t interval_;
    size_t max_;
    std::vector<uint64_t> last_;
    uint64_t last_end_;
    std::vector<Window> windows_;
};

}  // namespace gpusim::gpu
