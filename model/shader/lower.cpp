#include "shader/lower.hpp"

#include <algorithm>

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
    if (stage == Stage::Geometry) {
        using isa::GeomInput;
        prog.geom_input =
            m.has_mode(spv::ExecutionModeInputPoints)               ? GeomInput::Points
            : m.has_mode(spv::ExecutionModeInputLines)              ? GeomInput::Lines
            : m.has_mode(spv::ExecutionModeInputLinesAdjacency)     ? GeomInput::LinesAdjacency
            : m.has_mode(spv::ExecutionModeTriangles)               ? GeomInput::Triangles
            : m.has_mode(spv::ExecutionModeInputTrianglesAdjacency) ? GeomInput::TrianglesAdjacency
                                                                    : GeomInput::None;
        if (prog.geom_input == GeomInput::None)
            unsupported("a geometry shader without an input primitive");
        prog.geom_output =
            m.has_mode(spv::ExecutionModeOutputLineStrip)       ? isa::GeomOutput::LineStrip
            : m.has_mode(spv::ExecutionModeOutputTriangleStrip) ? isa::GeomOutput::TriangleStrip
                                                                : isa::GeomOutput::Points;
        prog.geom_max_vertices = m.mode_argument(spv::ExecutionModeOutputVertices).value_or(0);
        prog.geom_invocations =
            std::max<uint32_t>(1, m.mode_argument(spv::ExecutionModeInvocations).value_or(1));
    }
    walk(m.blocks()[0].label, kNone);
    control(Op::END);
    assemble();
    return std::move(prog);
}

// Register allocation: the register arrays take fixed blocks first, then
// linear scan over the live intervals (regalloc.hpp).
regalloc::Assignment Lowering::allocate() const {
    regalloc::Code c;
    c.vregs = nvregs;
    c.mutable_vreg = mutable_vreg;
    c.inputs = input_vregs;
    c.outputs = output_vregs;
    // A geometry shader's EMITs read every output: they live throughout.
    if (stage == Stage::Geometry)
        c.inputs.insert(c.inputs.end(), output_vregs.begin(), output_vregs.end());
    c.touches.resize(code.size());
    std::vector<uint32_t> open;
    for (uint32_t pos = 0; pos < code.size(); ++pos) {
        const VInstr& in = code[pos];
        std::vector<uint32_t>& t = c.touches[pos];
        auto touch = [&](uint32_t r) {
            if (r != kNone && !is_const(r)) t.push_back(r);
        };
        touch(in.dst);
        for (uint32_t s : in.src) touch(s);
        if (in.tex >= 0) {
            const VTex& x = texs[size_t(in.tex)];
            for (uint32_t d : x.dst) touch(d);
            for (uint32_t r : x.coord) touch(r);
            for (uint32_t e : x.extra) touch(e);
            touch(x.slot_index);
        }
        if (in.op == Op::LOOP) open.push_back(pos);
        if (in.op == Op::ENDLOOP) {
            c.loops.emplace_back(open.back(), pos);
            open.pop_back();
        }
    }
    uint32_t arrays = 0;
    for (uint32_t len : array_len) arrays += len;
    return regalloc::linear_scan(regalloc::live_intervals(c), arrays);
}

void Lowering::assemble() {
    const regalloc::Assignment regs = allocate();
    const uint32_t K = static_cast<uint32_t>(consts.size());
    std::vector<uint32_t> array_base(array_len.size());
    for (size_t a = 0, next = 0; a < array_len.size(); ++a) {
        array_base[a] = uint32_t(next);
        next += array_len[a];
    }
    const uint32_t used = regs.used;
    const std::vector<uint32_t>& phys = regs.phys;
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
            if (t.slot_index != kNone) op.slot_reg = map(t.slot_index);
            in.imm = static_cast<uint32_t>(prog.tex.size());
            prog.tex.push_back(op);
        }
        prog.code.push_back(in);
    }
    resolve_control();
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

// Branch targets: each IF, ELSE, LOOP and ENDLOOP names its match (IF -> its
// ELSE or ENDIF, ELSE -> ENDIF, LOOP <-> ENDLOOP), and each instruction that
// can leave a construct with no lane running (KILL, BREAK, CONT, CONTJOIN,
// ENDIF) names where the warp then goes.
void Lowering::resolve_control() {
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
