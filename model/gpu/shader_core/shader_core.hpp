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

#include <map>
#include <memory>

#include "gpu/protocol.hpp"
#include "gpu/shader_core/params.hpp"
#include "gpu/texture/texture_unit.hpp"

namespace gpusim::gpu {

#define GPUSIM_SHADER_CORE_STATS(X)                                                         \
    X(resident_warp_cycles, "warp-cycles", "resident warps summed over cycles (occupancy)") \
    X(vertex_warps, "warps", "vertex warps run")                                            \
    X(fragment_warps, "warps", "fragment warps run")                                        \
    X(control_warps, "warps", "tessellation control warps run")                             \
    X(evaluation_warps, "warps", "tessellation evaluation warps run")                       \
    X(geometry_warps, "warps", "geometry warps run")                                        \
    X(register_limited, "admissions",                                                       \
      "times a waiting warp could not start for want of registers while a slot was free")   \
    X(lane_instructions, "instructions", "instructions issued times active lanes")

GPUSIM_STALLS(CoreStall, Dependency, Texture, Pipe, Output)

struct ShaderCoreStats {
    GPUSIM_STATS(GPUSIM_SHADER_CORE_STATS)
    // "NAME.instructions.CLASS": warp instructions issued of each class.
    std::array<Counter, isa::kNumClasses> instructions;
    BlockTime<CoreStall> time;  // busy: issuing at least one instruction
};

class ShaderCore : public sc_core::sc_module, public MemSink {
  public:
    // `texture_unit`: whether to build one (not when no program of the trace samples).
    ShaderCore(sc_core::sc_module_name name, Context& ctx, const ShaderCoreParams& p,
               const TextureUnitParams& tex, bool texture_unit);

    sc_core::sc_fifo_in<WarpJob> in;
    sc_core::sc_fifo_out<FragmentDone> to_rop;
    MemPort memory;  // the texture L1's level below (the L2)
    // A vertex, control or evaluation warp left the core.
    ProgressPort progress;

    uint32_t resident_warps() const { return resident_; }
    void mem_response(uint64_t tag, Tick at) override;
    const ShaderCoreStats& stats() const { return st_; }
    const TextureUnit* texture_unit() const { return tex_.get(); }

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
    void take_shaded(const WarpJob& j, Slot& w);
    void update_earliest(Slot& w);
    void finish(Slot& w);
    uint64_t issue_ready(Slot& w) const;
    int pick(uint64_t cycle);
    void issue(int slot, uint64_t cycle);
    const std::vector<Decoded>& decode(const isa::Program& p);

    Context& ctx_;
    ShaderCoreParams p_;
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

    ShaderCoreStats st_;
};

}  // namespace gpusim::gpu
