#include "shader/lower.hpp"

#include <algorithm>
#include <queue>

#include "shader/lowering.hpp"

namespace gpusim::shader {

namespace lowering {

uint32_t Lowering::vreg(bool mut) {
    mutable_vreg.push_back(mut);
    return nvregs++;
}

uint32_t Lowering::k(uint32_t bits) {
    auto it = const_index.find(bits);
    if (it != const_index.end()) return kConst | it->second;
    uint32_t i = static_cast<uint32_t>(consts.size());
    consts.push_back(bits);
    const_index[bits] = i;
    return kConst | i;
}

uint32_t Lowering::emit(Op op, uint32_t a, uint32_t b, uint32_t c, uint8_t flags) {
    VInstr in;
    in.op = op;
    in.flags = flags;
    in.dst = vreg();
    in.src = {a, b, c};
    code.push_back(in);
    return in.dst;
}

void Lowering::emit_to(uint32_t dst, Op op, uint32_t a, uint32_t b, uint32_t c) {
    VInstr in;
    in.op = op;
    in.dst = dst;
    in.src = {a, b, c};
    code.push_back(in);
}

void Lowering::control(Op op, uint32_t a) {
    VInstr in;
    in.op = op;
    in.src = {a, kNone, kNone};
    code.push_back(in);
}

const Val& Lowering::value(uint32_t id) {
    auto it = vals.find(id);
    if (it != vals.end()) return it->second;
    if (const spirv::Constant* c = m.constant(id)) {
        Val v;
        for (uint32_t s : c->scalars) v.r.push_back(k(s));
        return vals[id] = v;
    }
    unsupported(fmt::format("value %{} ({}) used before it is defined", id, m.name(id)));
}

uint32_t Lowering::scalar(uint32_t id) {
    const Val& v = value(id);
    if (v.r.size() != 1)
        unsupported(fmt::format("%{} used as a scalar but has {} components", id, v.r.size()));
    return v.r[0];
}

// Constant integer value of an id (for indices), or nullopt.
std::optional<uint32_t> Lowering::const_int(uint32_t id) {
    const spirv::Constant* c = m.constant(id);
    if (!c || c->scalars.size() != 1) return std::nullopt;
    return c->scalars[0];
}

isa::Program Lowering::run() {
    prog.name = name;
    prog.stage = static_cast<uint8_t>(stage);
    if (m.num_functions() != 1) unsupported("a shader whose functions were not all inlined");
    scan_dynamic_indexing();
    declare_variables();
    allocate_phis();
    // Variable initializers.
    for (const auto* list : {&m.globals(), &m.locals()}) {
        for (const auto& v : *list) {
            if (!v.initializer) continue;
            Ptr p;
            p.var = v.id;
            p.type = vars.at(v.id).pointee;
            store(p, value(*v.initializer));
        }
    }
    prog.early_fragment_tests = m.has_mode(spv::ExecutionModeEarlyFragmentTests);
    if (stage == Stage::TessControl) {
        const auto n = m.mode_argument(spv::ExecutionModeOutputVertices);
        if (!n || *n == 0 || *n > isa::kPatchMaxVertices)
            unsupported(fmt::format("an output patch of {} vertices", n.value_or(0)));
        prog.tess_output_vertices = *n;
    }
    if (stage == Stage::TessEval) {
        using isa::TessDomain;
        prog.tess_domain = m.has_mode(spv::ExecutionModeTriangles)  ? TessDomain::Triangles
                           : m.has_mode(spv::ExecutionModeQuads)    ? TessDomain::Quads
                           : m.has_mode(spv::ExecutionModeIsolines) ? TessDomain::Isolines
                                                                    : TessDomain::None;
        if (prog.tess_domain == TessDomain::None)
            unsupported("a tessellation evaluation shader without a domain");
        prog.tess_spacing =
            m.has_mode(spv::ExecutionModeSpacingFractionalEven)  ? isa::TessSpacing::FractionalEven
            : m.has_mode(spv::ExecutionModeSpacingFractionalOdd) ? isa::TessSpacing::FractionalOdd
                                                                 : isa::TessSpacing::Equal;
        prog.tess_cw = m.has_mode(spv::ExecutionModeVertexOrderCw);
        prog.tess_point_mode = m.has_mode(spv::ExecutionModePointMode);
    }
    walk(m.blocks()[0].label, kNone);
    control(Op::END);
    assemble();
    return std::move(prog);
}

void Lowering::assemble() {
    const size_t n = code.size();
    // Live intervals over the linear code.
    std::vector<uint32_t> start(nvregs, UINT32_MAX), end(nvregs, 0);
    auto touch = [&](uint32_t r, uint32_t pos) {
        if (r == kNone || is_const(r)) return;
        start[r] = std::min(start[r], pos);
        end[r] = std::max(end[r], pos);
    };
    for (uint32_t pos = 0; pos < n; ++pos) {
        const VInstr& in = code[pos];
        touch(in.dst, pos);
        for (uint32_t s : in.src) touch(s, pos);
        if (in.tex >= 0) {
            const VTex& t = texs[size_t(in.tex)];
            for (uint32_t d : t.dst) touch(d, pos);
            for (uint32_t c : t.coord) touch(c, pos);
            for (uint32_t e : t.extra) touch(e, pos);
        }
    }
    const uint32_t last = static_cast<uint32_t>(n - 1);
    for (uint32_t r : input_vregs) start[r] = 0, end[r] = std::max(end[r], 0u);
    for (uint32_t r : output_vregs) start[r] = 0, end[r] = last;
    // Loops: a value live into a loop stays live to its end, and a variable
    // touched inside a loop lives across the whole loop.
    std::vector<std::pair<uint32_t, uint32_t>> loop_ranges;
    {
        std::vector<uint32_t> open;
        for (uint32_t pos = 0; pos < n; ++pos) {
            if (code[pos].op == Op::LOOP) open.push_back(pos);
            if (code[pos].op == Op::ENDLOOP) {
                loop_ranges.emplace_back(open.back(), pos);
                open.pop_back();
            }
        }
    }
    for (bool changed = true; changed;) {
        changed = false;
        for (auto [ls, le] : loop_ranges) {
            for (uint32_t r = 0; r < nvregs; ++r) {
                if (start[r] == UINT32_MAX) continue;
                const bool overlaps = start[r] <= le && end[r] >= ls;
                if (!overlaps) continue;
                uint32_t ns = start[r], ne = end[r];
                if (mutable_vreg[r]) {
                    ns = std::min(ns, ls);
                    ne = std::max(ne, le);
                } else if (start[r] < ls) {
                    ne = std::max(ne, le);
                }
                if (ns != start[r] || ne != end[r]) {
                    start[r] = ns;
                    end[r] = ne;
                    changed = true;
                }
            }
        }
    }
    // Register arrays take fixed blocks first.
    const uint32_t K = static_cast<uint32_t>(consts.size());
    uint32_t next_phys = 0;
    std::vector<uint32_t> array_base(array_len.size());
    for (size_t a = 0; a < array_len.size(); ++a) {
        array_base[a] = next_phys;
        next_phys += array_len[a];
    }
    // Linear scan.
    std::vector<uint32_t> order;
    for (uint32_t r = 0; r < nvregs; ++r)
        if (start[r] != UINT32_MAX) order.push_back(r);
    std::sort(order.begin(), order.end(), [&](uint32_t a, uint32_t b) {
        return start[a] < start[b] || (start[a] == start[b] && a < b);
    });
    std::vector<uint32_t> phys(nvregs, 0);
    std::priority_queue<uint32_t, std::vector<uint32_t>, std::greater<>> free_regs;
    using Active = std::pair<uint32_t, uint32_t>;  // end, phys
    std::priority_queue<Active, std::vector<Active>, std::greater<>> active;
    uint32_t used = next_phys;
    for (uint32_t r : order) {
        while (!active.empty() && active.top().first < start[r]) {
            free_regs.push(active.top().second);
            active.pop();
        }
        uint32_t p;
        if (!free_regs.empty()) {
            p = free_regs.top();
            free_regs.pop();
        } else {
            p = used++;
        }
        phys[r] = p;
        active.push({end[r], p});
    }
    if (K + used > 0xffff)
        fail("{}: the shader needs {} registers, more than the ISA encodes", name, K + used);
    auto map = [&](uint32_t r) -> uint16_t {
        if (r == kNone) return 0;
        if (is_const(r)) return static_cast<uint16_t>(r & ~kConst);
        return static_cast<uint16_t>(K + phys[r]);
    };

    prog.consts = consts;
    prog.num_regs = K + used;
    prog.code.clear();
    for (const VInstr& v : code) {
        isa::Instr in;
        in.op = v.op;
        in.flags = v.flags;
        in.dst = v.dst == kNone ? 0 : map(v.dst);
        for (int i = 0; i < 3; ++i) in.src[size_t(i)] = map(v.src[size_t(i)]);
        in.imm = v.imm;
        if (v.array >= 0) {
            in.imm = K + array_base[size_t(v.array)] + v.imm;
            in.src[2] =
                static_cast<uint16_t>(array_len[size_t(v.array)] - v.imm);  // elements from imm on
        }
        if (v.tex >= 0) {
            const VTex& t = texs[size_t(v.tex)];
            isa::TexOperands op = t.op;
            for (int c = 0; c < 4; ++c) op.dst[size_t(c)] = map(t.dst[size_t(c)]);
            op.num_coords = static_cast<uint8_t>(t.coord.size());
            for (size_t c = 0; c < t.coord.size(); ++c) op.coord[c] = map(t.coord[c]);
            if (t.extra.size() > op.extra.size()) fail("{}: too many texture operands", name);
            op.num_extra = static_cast<uint8_t>(t.extra.size());
            for (size_t e = 0; e < t.extra.size(); ++e) op.extra[e] = map(t.extra[e]);
            in.imm = static_cast<uint32_t>(prog.tex.size());
            prog.tex.push_back(op);
        }
        prog.code.push_back(in);
    }
    // Control targets. match: IF -> its ELSE or ENDIF, ELSE -> ENDIF,
    // ENDIF -> IF, LOOP <-> ENDLOOP.
    const auto ncode = static_cast<uint32_t>(prog.code.size());
    std::vector<uint32_t> match(ncode, 0);
    {
        std::vector<uint32_t> open;  // IF or LOOP positions
        std::vector<uint32_t> else_of(ncode, UINT32_MAX);
        for (uint32_t pos = 0; pos < ncode; ++pos) {
            const Op op = prog.code[pos].op;
            if (op == Op::IF || op == Op::LOOP) {
                open.push_back(pos);
            } else if (op == Op::ELSE) {
                if (open.empty()) fail("{}: ELSE without IF", name);
                else_of[open.back()] = pos;
                match[open.back()] = pos;
            } else if (op == Op::ENDIF || op == Op::ENDLOOP) {
                if (open.empty()) fail("{}: unbalanced control flow", name);
                const uint32_t o = open.back();
                open.pop_back();
                if (else_of[o] != UINT32_MAX)
                    match[else_of[o]] = pos;
                else
                    match[o] = pos;
                match[pos] = o;
                if (op == Op::ENDLOOP) match[o] = pos;
            }
        }
        if (!open.empty()) fail("{}: unbalanced control flow", name);
    }
    // Where a warp with no lane left running goes from each point: the
    // instruction that closes the innermost enclosing construct (ELSE when in
    // a THEN part that has one, else ENDIF; ENDLOOP), or END.
    // A loop's CONTJOIN, if it has one.
    std::vector<uint32_t> contjoin(ncode, UINT32_MAX);
    {
        std::vector<uint32_t> open_loops;
        for (uint32_t pos = 0; pos < ncode; ++pos) {
            const Op op = prog.code[pos].op;
            if (op == Op::LOOP) open_loops.push_back(pos);
            if (op == Op::CONTJOIN) contjoin[open_loops.back()] = pos;
            if (op == Op::ENDLOOP) open_loops.pop_back();
        }
    }
    struct Open {
        uint32_t at;
        bool loop;
        bool in_second;  // after the ELSE, or after the loop's CONTJOIN
    };
    std::vector<Open> open;
    for (uint32_t pos = 0; pos < ncode; ++pos) {
        isa::Instr& in = prog.code[pos];
        if (in.op == Op::ENDIF || in.op == Op::ENDLOOP) open.pop_back();
        if (in.op == Op::ELSE || in.op == Op::CONTJOIN) open.back().in_second = true;
        uint32_t closer = ncode - 1;
        if (!open.empty()) {
            const Open& o = open.back();
            if (o.loop)
                closer =
                    !o.in_second && contjoin[o.at] != UINT32_MAX ? contjoin[o.at] : match[o.at];
            else if (!o.in_second)
                closer = match[o.at];  // the ELSE, or the ENDIF
            else
                closer = match[match[o.at]];  // the ELSE's ENDIF
        }
        switch (in.op) {
            case Op::IF:
            case Op::ELSE:
            case Op::LOOP:
            case Op::ENDLOOP:
                in.imm = match[pos];
                break;
            case Op::KILL:
            case Op::BREAK:
            case Op::CONT:
            case Op::CONTJOIN:
            case Op::ENDIF:
                in.imm = closer;
                break;
            default:
                break;
        }
        if (in.op == Op::IF || in.op == Op::LOOP) open.push_back({pos, in.op == Op::LOOP, false});
    }
    // Interface registers.
    auto finish_io = [&](std::vector<IoVarV>& from, std::vector<isa::IoVar>& to) {
        for (auto& v : from) {
            isa::IoVar io = v;
            io.regs.clear();
            for (uint32_t r : v.regs_v) io.regs.push_back(map(r));
            to.push_back(std::move(io));
        }
    };
    finish_io(prog_inputs_v, prog.inputs);
    finish_io(prog_outputs_v, prog.outputs);
}

}  // namespace lowering

isa::Program lower_to_isa(const std::vector<uint32_t>& spirv, Stage stage,
                          const ProgramInterface& iface, const std::string& name,
                          const LowerOptions& options) {
    spirv::Module m(spirv, name);
    return lowering::Lowering(m, stage, iface, name, options).run();
}

const isa::Program* NativeProgram::stage(Stage s) const {
    for (const auto& p : stages)
        if (p.stage == static_cast<uint8_t>(s)) return &p;
    return nullptr;
}

NativeProgram compile_native(const LinkedProgram& linked, const std::string& name) {
    NativeProgram np;
    np.iface = linked.iface;
    for (const auto& st : linked.stages)
        np.stages.push_back(lower_to_isa(st.spirv, st.stage, linked.iface,
                                         fmt::format("{} {}", name, stage_name(st.stage))));
    return np;
}

}  // namespace gpusim::shader
