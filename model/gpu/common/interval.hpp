#pragma once

// A stretch of simulated time (a draw, a frame, the run) and the statistics
// at both ends; its figures are differences of the two snapshots. Plain C++.

#include <cstdint>
#include <string>

#include "gpu/common/stats.hpp"

namespace gpusim::gpu {

using Tick = uint64_t;  // femtoseconds

// How a stretch was timed: at the detailed or the approximate level, a
// frame of both ("mixed"), or not simulated but extrapolated from a
// representative ("estimated").
enum class Level : uint8_t { Detailed, Approximate, Mixed, Estimated };
const char* level_name(Level l);

struct Interval {
    Tick start = 0, end = 0;
    Snapshot before, after;
    Level level = Level::Detailed;
    int64_t from = -1;   // an estimated stretch: its representative (draw or frame)
    double scale = 1.0;  // an estimated draw: its work over its representative's
    // A simulated draw: the time it added to its frame, from the previous
    // draw's retirement (or its own launch, if later) to its retirement.
    // With draws overlapping in the pipe (cp.draws_in_flight > 1) spans
    // overlap and this is less than end - start; at 1 it is equal.
    Tick own = 0;

    bool simulated() const { return !after.empty(); }
    uint64_t operator[](const Counter& c) const { return c.delta(before, after); }
};

// How a run's draws were timed, counted as they were.
struct DrawTally {
    uint64_t simulated = 0;      // at the detailed or approximate level
    uint64_t estimated = 0;      // extrapolated from a representative draw
    double spread = 0;           // the sum of those estimates' |scale - 1|
    bool any_estimated = false;  // extrapolated, or run functionally in a skipped frame
};

// `a` followed by extra statistics and time (the extrapolated draws of a
// frame that was simulated): from zero, so that its differences are the sum.
Interval combine(const Interval& a, const Snapshot& extra, Tick extra_span);
// A representative's figures scaled by `k` (rounded), as an estimated stretch.
Interval scaled(const Interval& rep, double k);

}  // namespace gpusim::gpu
