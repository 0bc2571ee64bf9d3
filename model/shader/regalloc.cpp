#include "shader/regalloc.hpp"

#include <algorithm>
#include <functional>
#include <queue>

namespace gpusim::shader::regalloc {

std::vector<Interval> live_intervals(const Code& c) {
    std::vector<Interval> live(c.vregs);
    for (uint32_t pos = 0; pos < c.touches.size(); ++pos)
        for (uint32_t r : c.touches[pos]) {
            live[r].start = std::min(live[r].start, pos);
            live[r].end = std::max(live[r].end, pos);
        }
    const uint32_t last = c.touches.empty() ? 0 : uint32_t(c.touches.size() - 1);
    for (uint32_t r : c.inputs) live[r].start = 0;
    for (uint32_t r : c.outputs) live[r] = {0, last};
    for (bool changed = true; changed;) {
        changed = false;
        for (auto [ls, le] : c.loops) {
            for (uint32_t r = 0; r < c.vregs; ++r) {
                Interval& i = live[r];
                if (!i.live() || !(i.start <= le && i.end >= ls)) continue;
                Interval n = i;
                if (c.mutable_vreg[r]) {
                    n.start = std::min(n.start, ls);
                    n.end = std::max(n.end, le);
                } else if (i.start < ls) {
                    n.end = std::max(n.end, le);
                }
                if (n.start != i.start || n.end != i.end) {
                    i = n;
                    changed = true;
                }
            }
        }
    }
    return live;
}

Assignment linear_scan(const std::vector<Interval>& live, uint32_t reserved) {
    std::vector<uint32_t> order;
    for (uint32_t r = 0; r < live.size(); ++r)
        if (live[r].live()) order.push_back(r);
    std::sort(order.begin(), order.end(), [&](uint32_t a, uint32_t b) {
        return live[a].start < live[b].start || (live[a].start == live[b].start && a < b);
    });
    Assignment out;
    out.phys.assign(live.size(), 0);
    std::priority_queue<uint32_t, std::vector<uint32_t>, std::greater<>> free_regs;
    using Active = std::pair<uint32_t, uint32_t>;  // end, phys
    std::priority_queue<Active, std::vector<Active>, std::greater<>> active;
    out.used = reserved;
    for (uint32_t r : order) {
        while (!active.empty() && active.top().first < live[r].start) {
            free_regs.push(active.top().second);
            active.pop();
        }
        uint32_t p;
        if (!free_regs.empty()) {
            p = free_regs.top();
            free_regs.pop();
        } else {
            p = out.used++;
        }
        out.phys[r] = p;
        active.push({live[r].end, p});
    }
    return out;
}

}  // namespace gpusim::shader::regalloc
