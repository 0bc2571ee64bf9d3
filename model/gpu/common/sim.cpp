#include "gpu/common/sim.hpp"

#include "func/pipeline.hpp"

namespace gpusim::gpu {

FragmentWarpPool::~FragmentWarpPool() {
    for (func::FragmentWarp* w : all_) delete w;
}

func::FragmentWarp* FragmentWarpPool::take() {
    if (free_.empty()) {
        all_.push_back(new func::FragmentWarp);
        return all_.back();
    }
    func::FragmentWarp* w = free_.back();
    free_.pop_back();
    return w;
}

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

void Context::declare_texture_formats(const std::vector<bool>& used) {
    if (!texture_formats.empty()) return;
    texture_formats.resize(size_t(gcs::Format::Count));
    for (size_t f = 1; f < texture_formats.size(); ++f) {
        if (f >= used.size() || !used[f]) continue;
        const std::string n =
            std::string("texture.format.") + std::string(gcs::format_info(gcs::Format(f)).name);
        TextureFormatCounters& c = texture_formats[f];
        c.texels =
            stats.add(n + ".texels", "texels", "texels the texture units read in this format");
        c.lines = stats.add(n + ".lines", "lines",
                            "texture L1 lines requested for textures of this format");
        c.l1_misses = stats.add(n + ".l1_misses", "lines", "of those, lines that missed in the L1");
        c.l2_bytes = stats.add(n + ".l2_bytes", "bytes",
                               "bytes the texture L1s filled from the L2 for this format");
        c.dram_bytes = stats.add(n + ".dram_bytes", "bytes",
                                 "bytes read from DRAM for texture lookups of this format");
    }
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
