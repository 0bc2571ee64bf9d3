// Structured control flow: selection and loop constructs become IF/ELSE/ENDIF and
// LOOP/BREAK/CONT/ENDLOOP, phis become moves on the incoming edges.

#include <algorithm>
#include <cmath>
#include <set>

#include "shader/lowering.hpp"

namespace gpusim::shader::lowering {

void Lowering::allocate_phis() {
    for (const auto& b : m.blocks())
        for (const auto& in : b.insts)
            if (in.op == spv::OpPhi) {
                Val v;
                v.r = fresh(ncomp(in.operand(0)), true);
                set(in.operand(1), std::move(v));
            }
}

// Moves for the phis of `to` along the edge from `from`, as one parallel copy.
void Lowering::phi_moves(uint32_t from, uint32_t to) {
    const spirv::Block& b = m.block(to);
    std::vector<std::pair<uint32_t, uint32_t>> moves;  // dst, src
    for (const auto& in : b.insts) {
        if (in.op != spv::OpPhi) break;
        const Val& dst = vals.at(in.operand(1));
        for (uint32_t i = 2; i + 1 < in.num_operands(); i += 2) {
            if (in.operand(i + 1) != from) continue;
            const Val& src = value(in.operand(i));
            for (size_t c = 0; c < dst.r.size(); ++c) moves.emplace_back(dst.r[c], src.r.at(c));
        }
    }
    std::set<uint32_t> dsts;
    for (auto [d, s] : moves) dsts.insert(d);
    bool conflict = false;
    for (auto [d, s] : moves) conflict = conflict || (dsts.count(s) && s != d);
    if (!conflict) {
        for (auto [d, s] : moves)
            if (d != s) mov(d, s);
        return;
    }
    std::vector<uint32_t> tmp;
    for (auto [d, s] : moves) tmp.push_back(emit(Op::MOV, s));
    for (size_t i = 0; i < moves.size(); ++i) mov(moves[i].first, tmp[i]);
}

Lowering::Edge Lowering::classify(uint32_t target, uint32_t stop) {
    if (target == stop) return Edge::Normal;
    if (!loops.empty()) {
        // A switch is on this stack too, with no header or continue target.
        const LoopCtx& l = loops.back();
        if (target == l.merge) return Edge::Break;
        if (target == l.header) return Edge::Back;
        if (target == l.cont) return Edge::Continue;
        for (size_t i = 0; i + 1 < loops.size(); ++i)
            if (target == loops[i].merge || target == loops[i].cont)
                unsupported("a break or continue out of more than one loop or switch");
    }
    return Edge::Normal;
}

// Takes the edge for the lanes where `cond` is true (ktrue(): all).
// Returns whether the walk stops here.
bool Lowering::take_edge(uint32_t from, uint32_t target, uint32_t stop, uint32_t cond) {
    Edge e = classify(target, stop);
    if (e == Edge::Normal) {
        phi_moves(from, target);
        return false;
    }
    if (e == Edge::Back) {
        phi_moves(from, target);
        return true;
    }
    const Op op = e == Edge::Break ? Op::BREAK : Op::CONT;
    if (e == Edge::Continue) loops.back().has_cont = true;
    const size_t before = code.size();
    const bool conditional = cond != ktrue();
    if (conditional) control(Op::IF, cond);
    phi_moves(from, target);
    const bool moved = code.size() > before + (conditional ? 1 : 0);
    if (conditional && !moved) {
        code.pop_back();  // the IF: no moves, so a conditional BREAK/CONT is enough
        control(op, cond);
    } else {
        control(op, ktrue());
        if (conditional) control(Op::ENDIF);
    }
    return true;
}

void Lowering::walk(uint32_t label, uint32_t stop) {
    while (label != stop && label != kStop) {
        const spirv::Block& b = m.block(label);
        if (b.is_loop_header && (loops.empty() || loops.back().header != label)) {
            label = emit_loop(b);
            continue;
        }
        if (!emitted.insert(label).second)
            fail(
                "{}: block %{} is reached twice: the control flow is not structured as SPIR-V "
                "requires",
                name, label);
        body(b);
        label = terminate(b, stop);
    }
}

// Emits the branch at the end of `b`; returns the next block to walk in
// this region, or kStop.
uint32_t Lowering::terminate(const spirv::Block& b, uint32_t stop) {
    const Inst* t = b.terminator();
    if (!t) fail("{}: block %{} has no terminator", name, b.label);
    cur = t;
    switch (t->op) {
        case spv::OpBranch: {
            uint32_t target = t->operand(0);
            if (take_edge(b.label, target, stop, ktrue())) return kStop;
            return target;
        }
        case spv::OpBranchConditional: {
            const uint32_t c = scalar(t->operand(0));
            const uint32_t T = t->operand(1), F = t->operand(2);
            if (b.merge && !b.is_loop_header) {
                const uint32_t S = *b.merge;
                control(Op::IF, c);
                arm(b.label, T, S);
                const size_t else_at = code.size();
                control(Op::ELSE);
                const size_t else_start = code.size();
                arm(b.label, F, S);
                if (code.size() == else_start)
                    code.erase(code.begin() + long(else_at));  // empty ELSE
                control(Op::ENDIF);
                return S;
            }
            // A branch without its own selection construct: one side
            // leaves the loop, continues it, or closes the region.
            const Edge et = classify(T, stop), ef = classify(F, stop);
            if (T == F) {
                if (take_edge(b.label, T, stop, ktrue())) return kStop;
                return T;
            }
            auto special = [](Edge e) { return e == Edge::Break || e == Edge::Continue; };
            if (special(et) && !special(ef)) {
                take_edge(b.label, T, stop, c);
                if (take_edge(b.label, F, stop, ktrue())) return kStop;
                return F;
            }
            if (special(ef) && !special(et)) {
                take_edge(b.label, F, stop, emit(Op::NOT, c));
                if (take_edge(b.label, T, stop, ktrue())) return kStop;
                return T;
            }
            if (special(et) && special(ef)) {
                take_edge(b.label, T, stop, c);
                take_edge(b.label, F, stop, ktrue());
                return kStop;
            }
            if (et == Edge::Back || ef == Edge::Back) {
                // Both stay in the loop: one goes round, one closes the region.
                unsupported("a conditional back edge without a loop exit");
            }
            unsupported("a conditional branch without a merge block");
        }
        case spv::OpSwitch: {
            // A switch is a breakable construct: a branch to its merge
            // from anywhere inside it (a case's break, or the early
            // returns SPIRV-Tools' merge-return pass turns into breaks)
            // leaves it. It runs as a loop of one iteration.
            if (!b.merge) unsupported("a switch without a merge block");
            const uint32_t S = *b.merge;
            const uint32_t sel_reg = scalar(t->operand(0));
            const uint32_t dflt = t->operand(1);
            std::vector<std::pair<uint32_t, std::vector<uint32_t>>> cases;  // target, literals
            for (uint32_t i = 2; i + 1 < t->num_operands(); i += 2) {
                uint32_t litv = t->operand(i), target = t->operand(i + 1);
                if (target == dflt) continue;
                auto it = std::find_if(cases.begin(), cases.end(),
                                       [&](auto& c) { return c.first == target; });
                if (it == cases.end())
                    cases.push_back({target, {litv}});
                else
                    it->second.push_back(litv);
            }
            control(Op::LOOP);
            loops.push_back({kNone, S, kNone, false});
            for (const auto& [target, lits] : cases) {
                uint32_t c = kNone;
                for (uint32_t lv : lits) {
                    uint32_t e = emit(Op::IEQ, sel_reg, k(lv));
                    c = c == kNone ? e : emit(Op::OR, c, e);
                }
                control(Op::IF, c);
                arm(b.label, target, S);
                control(Op::ELSE);
            }
            arm(b.label, dflt, S);
            for (size_t i = 0; i < cases.size(); ++i) control(Op::ENDIF);
            control(Op::BREAK, ktrue());
            control(Op::ENDLOOP);
            loops.pop_back();
            return S;
        }
        case spv::OpReturn:
            if (!loops.empty() || stop != kNone)
                unsupported("a return from inside a branch or loop");
            return kStop;
        case spv::OpKill:
        case spv::OpTerminateInvocation:
            control(Op::KILL, ktrue());
            prog.discards = true;
            return kStop;
        case spv::OpUnreachable:
            return kStop;
        case spv::OpReturnValue:
            unsupported("a function returning a value");
        default:
            unsupported(fmt::format("terminator {}", int(t->op)));
    }
}

void Lowering::arm(uint32_t from, uint32_t target, uint32_t stop) {
    if (take_edge(from, target, stop, ktrue())) return;
    if (target == stop) return;
    walk(target, stop);
}

uint32_t Lowering::emit_loop(const spirv::Block& h) {
    if (!emitted.insert(h.label).second)
        fail("{}: loop header %{} is reached twice", name, h.label);
    const uint32_t M = *h.merge, C = *h.cont;
    control(Op::LOOP);
    loops.push_back({h.label, M, C, false});
    body(h);
    uint32_t next = terminate(h, C);
    if (next != kStop && next != C) walk(next, C);
    if (loops.back().has_cont) control(Op::CONTJOIN);
    if (C != h.label) {
        if (!emitted.count(C)) walk(C, h.label);
    }
    control(Op::ENDLOOP);
    loops.pop_back();
    return M;
}

}  // namespace gpusim::shader::lowering
