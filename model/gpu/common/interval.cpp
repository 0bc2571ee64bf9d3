#include "gpu/common/interval.hpp"

namespace gpusim::gpu {

const char* level_name(Level l) {
    switch (l) {
        case Level::Detailed:
            return "detailed";
        case Level::Approximate:
            return "approximate";
        case Level::Mixed:
            return "mixed";
        case Level::Estimated:
            return "estimated";
    }
    return "?";
}

Interval combine(const Interval& a, const Snapshot& extra, Tick extra_span) {
    Interval out;
    out.level = a.level;
    out.start = 0;
    out.end = (a.end - a.start) + extra_span;
    out.before.assign(a.after.size(), 0);
    out.after.resize(a.after.size());
    for (size_t i = 0; i < a.after.size(); ++i)
        out.after[i] = a.after[i] - a.before[i] + (i < extra.size() ? extra[i] : 0);
    return out;
}

Interval scaled(const Interval& rep, double k) {
    Interval out;
    out.start = 0;
    // A draw stands for the time it added to its frame, not its span
    // (which overlaps its neighbours' when draws overlap).
    const Tick span = rep.own ? rep.own : rep.end - rep.start;
    out.end = Tick(double(span) * k + 0.5);
    out.own = rep.own ? out.end : 0;
    out.before.assign(rep.after.size(), 0);
    out.after.resize(rep.after.size());
    for (size_t i = 0; i < rep.after.size(); ++i)
        out.after[i] = uint64_t(double(rep.after[i] - rep.before[i]) * k + 0.5);
    out.scale = k;
    out.level = Level::Estimated;
    return out;
}

}  // namespace gpusim::gpu
