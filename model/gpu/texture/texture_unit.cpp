#include "gpu/texture/texture_unit.hpp"

#include <bit>

namespace gpusim::gpu {

TextureUnit::TextureUnit(sc_core::sc_module_name name, Context& ctx, const TextureUnitParams& p,
                         MemSink* owner)
    : sc_module(name),
      ctx_(ctx),
      owner_(owner),
      rate_(p.texels_per_clock),
      latency_(p.latency),
      line_shift_(uint32_t(std::countr_zero(p.l1.geometry.line_bytes))),
      l1_((std::string(basename()) + "_l1").c_str(), ctx, ctx.core, p.l1, "texture_l1") {
    const std::string n = basename();
    st_.time = ctx.block<NoStall>(n, ctx.core, "the filtering pipeline was working", "texture");
    for (size_t m = 0; m < 4; ++m)
        st_.mode[m].declare(ctx.stats, n + "." + func::filter_mode_name(func::FilterMode(m)));
}

void TextureUnit::issue(const isa::WarpTrace& trace, uint32_t tex, Tick at, uint64_t tag,
                        DrawBusy* draw) {
    const isa::WarpTrace::Tex& t = trace.tex[tex];
    const Clock& clk = ctx_.core;
    // The filter mode of most of the op's texels names its lines and misses.
    size_t mode = 0;
    for (size_t m = 0; m < 4; ++m) {
        st_.mode[m].texels += t.mode_texels[m];
        st_.mode[m].probes += t.mode_probes[m];
        if (t.mode_texels[m] > t.mode_texels[mode]) mode = m;
    }
    TextureModeStats& ms = st_.mode[mode];
    const uint64_t cycles = std::max<uint64_t>(1, (t.texels + rate_ - 1) / rate_);
    const Tick start = std::max(clk.edge_at_or_after(at), pipe_free_);
    pipe_free_ = start + cycles * clk.period;
    ctx_.busy(st_.time, start, cycles, draw);
    uint32_t slot;
    if (!free_.empty()) {
        slot = free_.back();
        free_.pop_back();
    } else {
        slot = uint32_t(ops_.size());
        ops_.emplace_back();
    }
    Op& op = ops_[slot];
    op = Op{tag, 1, pipe_free_ + Tick(latency_) * clk.period};
    Context::TextureFormatCounters* fs = ctx_.texture_format(t.format);
    if (fs) {
        fs->texels += t.texels;
        fs->lines += t.lines_end - t.lines_begin;
    }
    for (uint32_t i = t.lines_begin; i < t.lines_end; ++i) {
        ++ms.lines;
        MemRequest r{trace.lines[i], false, false, Client::Texture,
                     uint8_t(mode),  this,  slot,  t.format};
        const Tick ready = l1_.request(r, start);
        if (ready != kNeverTick) {
            ++ms.l1_hits;
            op.ready = std::max(op.ready, ready);
        } else {
            ++ms.l1_misses;
            if (fs) ++fs->l1_misses;
            ++op.outstanding;
        }
    }
    mem_response(slot, now_tick());  // the issue itself: completes now if every line hit
}

void TextureUnit::mem_response(uint64_t slot, Tick at) {
    Op& op = ops_[slot];
    op.ready = std::max(op.ready, at);
    if (--op.outstanding) return;
    ctx_.events->at(op.ready, owner_, op.tag);
    free_.push_back(uint32_t(slot));
}

}  // namespace gpusim::gpu
