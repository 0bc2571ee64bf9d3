#include "gpu/texture_unit.hpp"

#include <bit>

namespace gpusim::gpu {

namespace {
const char* kModes[] = {"nearest", "bilinear", "trilinear", "anisotropic"};
}  // namespace

TextureUnit::TextureUnit(sc_core::sc_module_name name, Context& ctx, const config::GpuConfig& cfg,
                         MemTarget* l2, MemSink* owner)
    : sc_module(name),
      ctx_(ctx),
      owner_(owner),
      rate_(uint32_t(cfg.tex_texels_per_clock)),
      latency_(uint32_t(cfg.tex_latency)),
      line_shift_(uint32_t(std::countr_zero(uint64_t(cfg.tex_l1_line)))),
      l1_((std::string(basename()) + "_l1").c_str(), ctx, ctx.core,
          cache_params(cfg.tex_l1_kb, cfg.tex_l1_ways, cfg.tex_l1_line, cfg.l2_replacement, 1, 4,
                       cfg.tex_l1_mshrs, Client::Texture),
          l2) {
    const std::string n = basename();
    block_ = &ctx.block(n, ctx.core, "the filtering pipeline was working", {});
    for (size_t m = 0; m < 4; ++m) {
        const std::string k = n + "." + kModes[m];
        texels_[m] = &ctx.stats.add(k + ".texels", "texels", "texels read");
        probes_[m] = &ctx.stats.add(k + ".probes", "probes", "bilinear or point probes taken");
        lines_[m] = &ctx.stats.add(k + ".lines", "lines", "texture L1 lines requested");
        hits_[m] = &ctx.stats.add(k + ".l1_hits", "lines", "lines that hit in the texture L1");
        misses_[m] = &ctx.stats.add(k + ".l1_misses", "lines",
                                    "lines that missed in the texture L1 (fetched from the L2)");
    }
}

void TextureUnit::issue(const isa::WarpTrace& trace, uint32_t tex, Tick at, uint64_t tag) {
    const isa::WarpTrace::Tex& t = trace.tex[tex];
    const Clock& clk = ctx_.core;
    // The filter mode of most of the op's texels names its lines and misses.
    size_t mode = 0;
    for (size_t m = 0; m < 4; ++m) {
        *texels_[m] += t.mode_texels[m];
        *probes_[m] += t.mode_probes[m];
        if (t.mode_texels[m] > t.mode_texels[mode]) mode = m;
    }
    const uint64_t cycles = std::max<uint64_t>(1, (t.texels + rate_ - 1) / rate_);
    const Tick start = std::max(clk.edge_at_or_after(at), pipe_free_);
    pipe_free_ = start + cycles * clk.period;
    ctx_.busy(*block_, start, cycles);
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
    for (uint32_t i = t.lines_begin; i < t.lines_end; ++i) {
        ++*lines_[mode];
        MemRequest r{trace.lines[i], false, false, Client::Texture, uint8_t(mode), this, slot};
        const Tick ready = l1_.request(r, start);
        if (ready != kNeverTick) {
            ++*hits_[mode];
            op.ready = std::max(op.ready, ready);
        } else {
            ++*misses_[mode];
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
