#pragma once

// A unified shader core in the timing model. Vertex batches and fragment
// warps arrive on its input queue; a warp is admitted when a warp slot and
// registers for it are free (the register file limits occupancy), shaded
// by the functional interpreter, which records what it executed, and then
// replayed here cycle by cycle: each cycle the scheduler (gpu.scheduler:
// loose round robin, the next slot after the one that issued last, or
// greedy-then-oldest, the warp that issued last while it can and then the
// oldest that can) issues up to issue_width instructions from warps
// whose operands are ready and whose functional unit is free. Results
// arrive after the class's latency; a unit of `lanes` lanes takes
// warp_width / lanes cycles per instruction. Texture instructions go to the
// core's texture unit and only their results' readers wait, so a miss
// stalls one warp and the others hide it.
//
// The core runs ahead of simulated time by at most sim.quantum_cycles
// (temporal decoupling) and synchronises whenever it talks to another block.

#include <memory>

#include "config/config.hpp"
#include "gpu/protocol.hpp"
#include "gpu/texture_unit.hpp"

namespace gpusim::gpu {

class ShaderCore : public sc_core::sc_module, public MemSink {
  public:
    ShaderCore(sc_core::sc_module_name name, Context& ctx, const config::GpuConfig& cfg,
               MemTarget* l2, sc_core::sc_fifo<FragmentDone>& rop,
               std::function<void(const WarpJob&)> geometry_done, bool texture_unit);

    sc_core::sc_fifo<WarpJob> in;
    uint32_t resident_warps() const { return resident_; }
    void mem_response(uint64_t tag, Tick at) override;

    struct Decoded {
        isa::OpClass cls;
        uint8_t nsrc = 0, ndst = 0;
        bool control = false;  // branch or mask change: the warp waits branch_latency
        uint16_t latency = 1, occupancy = 1;
        std::array<uint16_t, 12> src{};
        std::array<uint16_t, 4> dst{};
    };

  private:
    struct Slot {
        bool used = false;
        WarpJob job;
        isa::WarpTrace trace;
        const std::vector<Decoded>* code = nullptr;
        size_t next = 0;
        std::vector<uint64_t> ready;  // per register: the cycle its value is ready
        uint64_t not_before = 0, earliest = 0, last_write = 0;
        isa::OpClass next_cls{};  // the functional unit the next instruction needs
        uint32_t tex_pending = 0;
        uint32_t regs = 0;
        uint64_t age = 0;
        uint64_t started = 0;  // the cycle it was admitted
        bool done = false;     // every instruction issued and every result back
    };
    void run();
    bool admit(uint64_t cycle);
    void start(size_t slot, const WarpJob& j, uint32_t regs, uint64_t cycle);
    void update_earliest(Slot& w);
    void finish(Slot& w);
    uint64_t issue_ready(Slot& w) const;
    int pick(uint64_t cycle);
    void issue(int slot, uint64_t cycle);
    const std::vector<Decoded>& decode(const isa::Program& p);

    Context& ctx_;
    const config::GpuConfig& cfg_;
    sc_core::sc_fifo<FragmentDone>& rop_;
    std::function<void(const WarpJob&)>
        geometry_done_;                 // a vertex, control or evaluation warp left
    std::unique_ptr<TextureUnit> tex_;  // none when no program of the trace samples a texture
    std::vector<Slot> slots_;
    std::vector<int> active_;  // used slots, oldest first
    uint32_t regs_free_;
    uint32_t width_;
    bool gto_;  // the scheduler: greedy then oldest, or loose round robin
    int last_ = -1;
    uint64_t age_ = 0;
    uint64_t retire_at_ = UINT64_MAX;  // the earliest cycle a done warp may leave
    uint64_t warps_retired_ = 0;
    uint32_t resident_ = 0;
    WarpJob pending_;  // read from the queue, waiting for registers
    bool have_pending_ = false;
    std::array<uint64_t, isa::kNumClasses> fu_free_{};
    sc_core::sc_event wake_;
    std::map<const isa::Program*, std::vector<Decoded>> decoded_;

    Block* block_;
    uint64_t *st_dep_, *st_tex_, *st_pipe_, *st_out_;
    uint64_t *warp_cycles_, *vs_warps_, *ps_warps_, *tcs_warps_, *tes_warps_, *reg_limited_;
    std::array<uint64_t*, isa::kNumClasses> instr_{};
    uint64_t* lane_instr_;
};

}  // namespace gpusim::gpu
