#pragma once

// Register allocation for the lowering (plain C++): live intervals of
// virtual registers over the linear code, widened across structured loops,
// then linear scan onto physical registers.

#include <cstdint>
#include <utility>
#include <vector>

namespace gpusim::shader::regalloc {

// What allocation needs to know of the code.
struct Code {
    uint32_t vregs = 0;
    // Per instruction, the virtual registers it writes or reads.
    std::vector<std::vector<uint32_t>> touches;
    // Each loop's LOOP and ENDLOOP positions.
    std::vector<std::pair<uint32_t, uint32_t>> loops;
    // Per virtual register: a variable, written more than once (else a
    // value, written once before its reads).
    std::vector<bool> mutable_vreg;
    std::vector<uint32_t> inputs;   // live from the first instruction
    std::vector<uint32_t> outputs;  // live to the last
};

struct Interval {
    uint32_t start = UINT32_MAX, end = 0;  // instruction positions, inclusive
    bool live() const { return start != UINT32_MAX; }
    bool overlaps(const Interval& o) const { return start <= o.end && o.start <= end; }
};

// Where each virtual register is live. A value live into a loop stays live
// to the loop's end (the next iteration reads it again), and a variable
// touched inside a loop lives across the whole loop (its value flows round
// the back edge); widening repeats until no interval moves, as loops nest.
std::vector<Interval> live_intervals(const Code& c);

struct Assignment {
    std::vector<uint32_t> phys;  // per virtual register
    uint32_t used = 0;           // physical registers used, the reserved ones included
};

// Linear scan in order of start (then register number): a register is free
// again once the interval that held it ended before the next one starts;
// the lowest free register is taken. Registers 0 .. reserved-1 are never
// handed out (the register arrays' blocks).
Assignment linear_scan(const std::vector<Interval>& live, uint32_t reserved);

}  // namespace gpusim::shader::regalloc
