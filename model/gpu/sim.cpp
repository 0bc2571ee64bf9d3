#include "gpu/sim.hpp"

namespace gpusim::gpu {

EventQueue::EventQueue(sc_core::sc_module_name n) : sc_module(n) {
    SC_HAS_PROCESS(EventQueue);
    SC_METHOD(fire);
    sensitive << ev_;
    dont_initialize();
}

void EventQueue::at(Tick t, MemSink* s, uint64_t tag) {
    const Tick n = now_tick();
    if (t < n) t = n;
    heap_.push({t, seq_++, s, tag});
    ev_.notify(to_time(t - n));
}

void EventQueue::fire() {
    observe_time();
    const Tick n = now_tick();
    while (!heap_.empty() && heap_.top().t <= n) {
        const Item it = heap_.top();
        heap_.pop();
        it.sink->mem_response(it.tag, n);
    }
    if (!heap_.empty()) ev_.notify(to_time(heap_.top().t - n));
}

uint64_t& Stats::add(const std::string& name, const std::string& unit,
                     const std::string& description) {
    if (index(name) != std::string::npos)
        throw std::logic_error("statistic " + name + " declared twice");
    info_.push_back({name, unit, description});
    values_.push_back(0);
    return values_.back();
}

size_t Stats::index(const std::string& name) const {
    for (size_t i = 0; i < info_.size(); ++i)
        if (info_[i].name == name) return i;
    return std::string::npos;
}

void Context::busy(Block& b, Tick start, uint64_t cycles) {
    *b.busy += cycles;
    if (batches.on && cycles) batches.add(&b, start, start + cycles * b.clock->period, cycles);
}

Block& Context::block(const std::string& name, const Clock& clk, const std::string& what,
                      std::vector<std::string> causes) {
    Block b;
    b.name = name;
    b.clock = &clk;
    b.busy = &stats.add(name + ".busy", "cycles", "cycles " + what);
    for (const auto& c : causes)
        b.stalls.emplace_back(c,
                              &stats.add(name + ".stall." + c, "cycles", "cycles stalled on " + c));
    blocks.push_back(std::move(b));
    return blocks.back();
}

}  // namespace gpusim::gpu
