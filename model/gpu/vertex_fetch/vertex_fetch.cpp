#include "gpu/vertex_fetch/vertex_fetch.hpp"

#include <algorithm>
#include <deque>

namespace gpusim::gpu {

VertexFetch::VertexFetch(sc_core::sc_module_name n, Context& ctx, const VertexFetchParams& p)
    : sc_module(n),
      in("in"),
      to_cores("to_cores"),
      memory("memory"),
      ctx_(ctx),
      rate_(p.attributes_per_clock),
      l1_("vertex_l1", ctx, ctx.core, p.l1),
      cores_(to_cores) {
    l1_.below(memory);
    for (uint32_t i = 0; i < p.batches_in_flight; ++i)
        batch_mem_.push_back(std::make_unique<MemWaiter>());
    time_ = ctx.block<VertexFetchStall>(basename(), ctx.core, "fetching attributes");
    SC_HAS_PROCESS(VertexFetch);
    SC_THREAD(run);
}

void VertexFetch::run() {
    ctx_.guard([&] {
        const Clock& clk = ctx_.core;
        const uint32_t shift = uint32_t(std::countr_zero(uint64_t(l1_.line_bytes())));
        std::vector<std::pair<uint64_t, uint32_t>> attrs;
        std::vector<uint64_t> lines;
        for (;;) {
            DrawJob job = in.read();
            func::DrawRun& run = *job.draw->run;
            // The index buffer, line by line.
            if (run.index_bytes()) {
                const uint64_t a = run.index_address(), e = a + run.index_bytes();
                const Tick t = clk.edge_at_or_after(now_tick());
                for (uint64_t l = a >> shift; l <= (e - 1) >> shift; ++l)
                    mem_.request(l1_, {l, false, false, Client::Index}, t);
                const Tick t0 = now_tick();
                mem_.wait_all();
                time_.stall(VertexFetchStall::Memory) += clk.cycle_of(now_tick() - t0);
            }
            // Attribute fetches of up to batches_in_flight batches overlap;
            // batches go to the cores in order as their data arrives.
            struct Flight {
                size_t batch;
                MemWaiter* mem;
                ShadeAhead::Task* shading;
            };
            std::deque<Flight> flight;
            auto dispatch_oldest = [&] {
                const Flight f = flight.front();
                flight.pop_front();
                const Tick t1 = now_tick();
                f.mem->wait_all();
                time_.stall(VertexFetchStall::Memory) += clk.cycle_of(now_tick() - t1);
                time_.stall(VertexFetchStall::Output) +=
                    cores_.send({WarpJob::Vertex, job.draw, f.batch, nullptr, f.shading}, clk);
            };
            // Host threads shade the batches while their data is fetched,
            // unless a later stage of the draw reads the vertex shader's
            // outputs as it grows them (tessellation, geometry shaders) or
            // the draw samples its own target.
            const bool ahead =
                ctx_.shade && !run.tessellated() && !run.has_geometry() && !run.feedback();
            const size_t n = run.vertex_batches().size();
            for (size_t b = 0; b < n; ++b) {
                if (flight.size() == batch_mem_.size()) dispatch_oldest();
                run.attribute_addresses(b, attrs);
                lines.clear();
                for (const auto& [addr, bytes] : attrs)
                    for (uint64_t l = addr >> shift; l <= (addr + std::max(bytes, 1u) - 1) >> shift;
                         ++l)
                        lines.push_back(l);
                std::sort(lines.begin(), lines.end());
                lines.erase(std::unique(lines.begin(), lines.end()), lines.end());
                MemWaiter* w = batch_mem_[b % batch_mem_.size()].get();
                const Tick t = clk.edge_at_or_after(now_tick());
                for (uint64_t l : lines) w->request(l1_, {l, false, false, Client::Vertex}, t);
                // (Not the first: its core takes it at once, and handing
                // it over would only move it to another thread's cache.)
                flight.push_back(
                    {b, w, ahead && b > 0 ? ctx_.shade->submit_vertices(run, b) : nullptr});
                const uint64_t cycles = std::max<uint64_t>(1, (attrs.size() + rate_ - 1) / rate_);
                ctx_.busy(time_, t, cycles, &job.draw->busy);
                wait_until(t + cycles * clk.period);
            }
            while (!flight.empty()) dispatch_oldest();
        }
    });
}

}  // namespace gpusim::gpu
