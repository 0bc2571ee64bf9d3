#include "gpu/common/sim.hpp"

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

void Context::busy(Block& b, Tick start, uint64_t cycles, DrawBusy* draw) {
    b.busy += cycles;
    if (draw) charge(*draw, b, cycles);
    if (batches.on && cycles) batches.add(&b, start, start + cycles * b.clock->period, cycles);
}

Block& Context::add_block(const std::string& name, const Clock& clk, const std::string& what,
                          const std::vector<std::string>& causes) {
    Block b;
    b.id = uint32_t(blocks.size());
    b.name = name;
    b.clock = &clk;
    b.busy = stats.add(name + ".busy", "cycles", "cycles " + what);
    b.causes = causes;
    for (const auto& c : causes)
        b.stalls.push_back(stats.add(name + ".stall." + c, "cycles", "cycles stalled on " + c));
    blocks.push_back(std::move(b));
    return blocks.back();
}

}  // namespace gpusim::gpu
