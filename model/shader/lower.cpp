#include "shader/lower.hpp"

#include <glslang/SPIRV/GLSL.std.450.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <numbers>
#include <queue>
#include <set>
#include <unordered_map>
#include <unordered_set>

#include "common/error.hpp"
#include "shader/spirv_module.hpp"

namespace gpusim::shader {

namespace {

using isa::Op;
using spirv::Inst;
using spirv::Module;

constexpr uint32_t kConst = 0x80000000u;  // operand refers to constant bank entry
constexpr uint32_t kNone = 0xffffffffu;
constexpr uint32_t kStop = 0xfffffffeu;

bool is_const(uint32_t r) {
    return r != kNone && (r & kConst);
}

struct VTex {
    isa::TexOperands op;
    std::array<uint32_t, 4> dst{};
    std::vector<uint32_t> coord, extra;
};

struct VInstr {
    Op op = Op::END;
    uint8_t flags = 0;
    uint32_t dst = kNone;
    std::array<uint32_t, 3> src{kNone, kNone, kNone};
    uint32_t imm = 0;
    int32_t tex = -1;    // index into texs
    int32_t array = -1;  // LDR/STR: register array
};

struct Val {
    std::vector<uint32_t> r;
};

struct Ptr {
    uint32_t var = 0;
    uint32_t type = 0;    // pointee
    uint32_t offset = 0;  // scalar index (registers) or byte offset (uniform)
    uint32_t matrix_stride = 16;
    std::vector<std::pair<uint32_t, uint32_t>> dyn;  // (index register, stride)
};

struct SamplerRef {
    uint32_t slot = 0;
    uint32_t image_type = 0;  // OpTypeImage
};

struct Var {
    enum Kind {
        Regs,
        RegArray,
        Uniform,
        InputRegs,
        InputInterp,
        Output,
        Sampler,
        PatchIn,
        PatchOut
    } kind = Regs;
    uint32_t pointee = 0;
    std::vector<uint32_t> regs;
    int32_t array = -1;
    // InputInterp
    uint32_t location = 0, component = 0;
    uint8_t interp = 0;
    // Sampler
    uint32_t slot = 0;
    // Uniform: where the variable starts, and for a loose uniform (no block
    // layout in the SPIR-V) the strides the interface gives.
    uint32_t base = 0;
    bool loose = false;
    uint32_t array_stride = 0, matrix_stride = 16;
    uint32_t block = 0;  // Uniform: 0 the default block, b + 1 named block b
    // PatchIn / PatchOut (tessellation stages): `base` is a dword of patch
    // memory; a per-vertex variable's outer array index is the vertex; the
    // tessellation levels are packed one dword per element.
    bool per_vertex = false, packed = false;
};

struct LoopCtx {
    uint32_t header, merge, cont;
    bool has_cont = false;  // a CONT was emitted: the continue block starts with CONTJOIN
};

class Lowering {
  public:
    Lowering(const Module& mod, Stage st, const ProgramInterface& ifc, std::string nm,
             const LowerOptions& o)
        : m(mod), stage(st), iface(ifc), name(std::move(nm)), opt(o) {}

    isa::Program run();

  private:
    const Module& m;
    Stage stage;
    const ProgramInterface& iface;
    std::string name;
    LowerOptions opt;

    std::vector<VInstr> code;
    std::vector<VTex> texs;
    std::vector<uint32_t> consts;
    std::unordered_map<uint32_t, uint32_t> const_index;
    uint32_t nvregs = 0;
    std::vector<bool> mutable_vreg;
    std::vector<uint32_t> array_len;
    std::vector<uint32_t> input_vregs, output_vregs;
    std::unordered_map<uint32_t, Val> vals;
    std::unordered_map<uint32_t, Ptr> ptrs;
    std::unordered_map<uint32_t, SamplerRef> samplers;
    std::unordered_map<uint32_t, Var> vars;
    std::vector<LoopCtx> loops;
    std::unordered_set<uint32_t> emitted;
    std::unordered_set<uint32_t> dynamic_vars;  // function/private variables indexed dynamically
    isa::Program prog;
    const Inst* cur = nullptr;

    // ---- errors ----------------------------------------------------------

    [[noreturn]] void unsupported(const std::string& what) {
        fail("{}: {} is not supported by the shader compiler", name, what);
    }

    // ---- registers and emission -----------------------------------------

    uint32_t vreg(bool mut = false) {
        mutable_vreg.push_back(mut);
        return nvregs++;
    }
    uint32_t k(uint32_t bits) {
        auto it = const_index.find(bits);
        if (it != const_index.end()) return kConst | it->second;
        uint32_t i = static_cast<uint32_t>(consts.size());
        consts.push_back(bits);
        const_index[bits] = i;
        return kConst | i;
    }
    uint32_t kf(float f) { return k(std::bit_cast<uint32_t>(f)); }
    uint32_t ktrue() { return k(0xffffffffu); }

    uint32_t emit(Op op, uint32_t a = kNone, uint32_t b = kNone, uint32_t c = kNone,
                  uint8_t flags = 0) {
        VInstr in;
        in.op = op;
        in.flags = flags;
        in.dst = vreg();
        in.src = {a, b, c};
        code.push_back(in);
        return in.dst;
    }
    void emit_to(uint32_t dst, Op op, uint32_t a, uint32_t b = kNone, uint32_t c = kNone) {
        VInstr in;
        in.op = op;
        in.dst = dst;
        in.src = {a, b, c};
        code.push_back(in);
    }
    void mov(uint32_t dst, uint32_t src) { emit_to(dst, Op::MOV, src); }
    void control(Op op, uint32_t a = kNone) {
        VInstr in;
        in.op = op;
        in.src = {a, kNone, kNone};
        code.push_back(in);
    }

    uint32_t fmul(uint32_t a, uint32_t b) { return emit(Op::FMUL, a, b); }
    uint32_t fadd(uint32_t a, uint32_t b) { return emit(Op::FADD, a, b); }
    uint32_t fsub(uint32_t a, uint32_t b) { return emit(Op::FSUB, a, b); }
    uint32_t fmad(uint32_t a, uint32_t b, uint32_t c) { return emit(Op::FMAD, a, b, c); }
    uint32_t sel(uint32_t c, uint32_t a, uint32_t b) { return emit(Op::SEL, c, a, b); }

    // ---- values ------------------------------------------------------------

    uint32_t ncomp(uint32_t type) { return m.scalar_count(type); }

    const Val& value(uint32_t id) {
        auto it = vals.find(id);
        if (it != vals.end()) return it->second;
        if (const spirv::Constant* c = m.constant(id)) {
            Val v;
            for (uint32_t s : c->scalars) v.r.push_back(k(s));
            return vals[id] = v;
        }
        unsupported(fmt::format("value %{} ({}) used before it is defined", id, m.name(id)));
    }
    uint32_t scalar(uint32_t id) {
        const Val& v = value(id);
        if (v.r.size() != 1)
            unsupported(fmt::format("%{} used as a scalar but has {} components", id, v.r.size()));
        return v.r[0];
    }
    void set(uint32_t id, Val v) { vals[id] = std::move(v); }
    uint32_t lit(const Inst& in, uint32_t i) { return in.operand(i); }

    // Constant integer value of an id (for indices), or nullopt.
    std::optional<uint32_t> const_int(uint32_t id) {
        const spirv::Constant* c = m.constant(id);
        if (!c || c->scalars.size() != 1) return std::nullopt;
        return c->scalars[0];
    }

    // ---- variables ---------------------------------------------------------

    void scan_dynamic_indexing() {
        // A function or private variable accessed with a non-constant index
        // becomes a register array.
        std::unordered_map<uint32_t, uint32_t> base_var;  // access chain id -> variable
        for (const auto& b : m.blocks()) {
            for (const auto& in : b.insts) {
                if (in.op != spv::OpAccessChain && in.op != spv::OpInBoundsAccessChain) continue;
                uint32_t base = in.operand(2);
                uint32_t var = base_var.count(base) ? base_var[base] : base;
                base_var[in.operand(1)] = var;
                for (uint32_t i = 3; i < in.num_operands(); ++i)
                    if (!m.constant(in.operand(i))) dynamic_vars.insert(var);
            }
        }
    }

    uint32_t per_location_components(uint32_t type) {
        const spirv::Type& t = m.type(type);
        switch (t.op) {
            case spv::OpTypeVector:
                return t.count;
            case spv::OpTypeMatrix:
                return m.type(t.elem).count;
            case spv::OpTypeArray:
                return per_location_components(t.elem);
            default:
                return 1;
        }
    }

    static isa::Builtin builtin_of(spv::BuiltIn b) {
        switch (b) {
            case spv::BuiltInVertexIndex:
            case spv::BuiltInVertexId:
                return isa::Builtin::VertexIndex;
            case spv::BuiltInInstanceIndex:
            case spv::BuiltInInstanceId:
                return isa::Builtin::InstanceIndex;
            case spv::BuiltInPosition:
                return isa::Builtin::Position;
            case spv::BuiltInPointSize:
                return isa::Builtin::PointSize;
            case spv::BuiltInFragCoord:
                return isa::Builtin::FragCoord;
            case spv::BuiltInFrontFacing:
                return isa::Builtin::FrontFacing;
            case spv::BuiltInPointCoord:
                return isa::Builtin::PointCoord;
            case spv::BuiltInFragDepth:
                return isa::Builtin::FragDepth;
            case spv::BuiltInHelperInvocation:
                return isa::Builtin::HelperInvocation;
            case spv::BuiltInInvocationId:
                return isa::Builtin::InvocationId;
            case spv::BuiltInPrimitiveId:
                return isa::Builtin::PrimitiveId;
            case spv::BuiltInPatchVertices:
                return isa::Builtin::PatchVertices;
            case spv::BuiltInTessCoord:
                return isa::Builtin::TessCoord;
            default:
                return isa::Builtin::None;
        }
    }

    std::vector<uint32_t> fresh(uint32_t n, bool mut) {
        std::vector<uint32_t> r(n);
        for (auto& x : r) x = vreg(mut);
        return r;
    }

    void declare_variables() {
        auto declare = [&](const spirv::Variable& v) {
            Var var;
            var.pointee = m.type(v.type).elem;
            const spirv::Decorations& d = m.decorations(v.id);
            const uint32_t n = ncomp(var.pointee);
            switch (v.storage) {
                case spv::StorageClassFunction:
                case spv::StorageClassPrivate: {
                    if (dynamic_vars.count(v.id)) {
                        var.kind = Var::RegArray;
                        var.array = static_cast<int32_t>(array_len.size());
                        array_len.push_back(n);
                    } else {
                        var.kind = Var::Regs;
                        var.regs = fresh(n, true);
                    }
                    break;
                }
                case spv::StorageClassUniform:
                case spv::StorageClassPushConstant: {
                    var.kind = Var::Uniform;
                    // The default block holds the loose uniforms; any other is a
                    // named block, found by its name.
                    const std::string block = m.name(var.pointee);
                    if (block == kDefaultUniformBlock) break;
                    const auto index = iface.block_index(block);
                    if (!index)
                        unsupported(fmt::format(
                            "uniform block {} (set {}, binding {}), missing from the interface",
                            block, d.set.value_or(0), d.binding.value_or(0)));
                    var.block = *index + 1;
                    break;
                }
                case spv::StorageClassUniformConstant: {
                    const spirv::Type& t = m.type(var.pointee);
                    const spirv::Type& base = t.op == spv::OpTypeArray ? m.type(t.elem) : t;
                    if (opt.loose_uniforms) {
                        declare_loose_uniform(v, var, base.op == spv::OpTypeSampledImage);
                        break;
                    }
                    if (base.op != spv::OpTypeSampledImage)
                        unsupported(
                            fmt::format("uniform {} of this type (images and separate samplers)",
                                        m.name(v.id)));
                    var.kind = Var::Sampler;
                    auto it = iface.sampler_binding_slot.find(d.binding.value_or(0));
                    if (it == iface.sampler_binding_slot.end())
                        unsupported(
                            fmt::format("sampler {} with binding {} missing from the interface",
                                        m.name(v.id), d.binding.value_or(0)));
                    var.slot = it->second;
                    break;
                }
                case spv::StorageClassInput:
                    declare_input(v, var, d, n);
                    break;
                case spv::StorageClassOutput:
                    declare_output(v, var, d, n);
                    break;
                default:
                    unsupported(fmt::format("variable {} in storage class {}", m.name(v.id),
                                            int(v.storage)));
            }
            vars[v.id] = std::move(var);
        };
        for (const auto& v : m.globals()) declare(v);
        for (const auto& v : m.locals()) declare(v);
    }

    void declare_loose_uniform(const spirv::Variable& v, Var& var, bool sampler) {
        const std::string n = m.name(v.id);
        for (const auto& u : iface.uniforms) {
            if (u.name != n) continue;
            if (sampler) {
                var.kind = Var::Sampler;
                var.slot = static_cast<uint32_t>(u.sampler_slot);
            } else {
                var.kind = Var::Uniform;
                var.loose = true;
                var.base = static_cast<uint32_t>(u.offset);
                var.array_stride = u.array_stride;
                var.matrix_stride = u.matrix_stride ? u.matrix_stride : 16;
            }
            return;
        }
        // Not in the interface: inactive. Reads give zeros (the block's end).
        var.kind = Var::Uniform;
        var.loose = true;
        var.base = 0x7fff0000u;
    }

    std::optional<uint32_t> named_location(const std::map<std::string, uint32_t>* table,
                                           const std::string& n) {
        if (!table) return std::nullopt;
        auto it = table->find(n);
        if (it == table->end()) return std::nullopt;
        return it->second;
    }

    bool tessellation() const { return stage == Stage::TessControl || stage == Stage::TessEval; }

    // Where a located tessellation input or output starts in patch memory.
    uint32_t patch_base(const spirv::Variable& v, const spirv::Decorations& d) {
        if (!d.location) unsupported(fmt::format("{} without a location", m.name(v.id)));
        if (d.component) unsupported(fmt::format("{} with a component qualifier", m.name(v.id)));
        if (*d.location +
                m.location_count(d.patch ? m.type(v.type).elem : m.type(m.type(v.type).elem).elem) >
            isa::kPatchUserLocations)
            unsupported(
                fmt::format("{} at location {}: tessellation stages take locations below {}",
                            m.name(v.id), *d.location, isa::kPatchUserLocations));
        return (d.patch ? isa::kPatchConstBase : 0) + *d.location * 4;
    }

    // Tessellation inputs and outputs live in patch memory, not registers.
    void declare_patch_var(const spirv::Variable& v, Var& var, const spirv::Decorations& d,
                           bool output) {
        var.kind = output ? Var::PatchOut : Var::PatchIn;
        if (d.builtin) {
            if (*d.builtin == spv::BuiltInTessLevelOuter)
                var.base = isa::kPatchTessOuterSlot;
            else if (*d.builtin == spv::BuiltInTessLevelInner)
                var.base = isa::kPatchTessInnerSlot;
            else
                unsupported(
                    fmt::format("built-in {} {}", output ? "output" : "input", int(*d.builtin)));
            var.packed = true;
            return;
        }
        var.per_vertex = !d.patch;
        const spirv::Type& t = m.type(var.pointee);
        if (var.per_vertex && t.op != spv::OpTypeArray)
            unsupported(fmt::format("per-vertex {} {} that is not an array",
                                    output ? "output" : "input", m.name(v.id)));
        if (var.per_vertex && m.type(t.elem).op == spv::OpTypeStruct) {
            var.base = 0;  // gl_in / gl_out: the members say where they are
            return;
        }
        if (t.op == spv::OpTypeStruct) unsupported(fmt::format("block {}", m.name(v.id)));
        var.base = patch_base(v, d);
    }

    void declare_input(const spirv::Variable& v, Var& var, const spirv::Decorations& d_in,
                       uint32_t n) {
        spirv::Decorations d = d_in;
        if (tessellation() && !(d.builtin && builtin_of(*d.builtin) != isa::Builtin::None)) {
            declare_patch_var(v, var, d, false);
            return;
        }
        if (!d.location && !d.builtin)
            d.location = named_location(opt.input_locations, m.name(v.id));
        const spirv::Type& t = m.type(var.pointee);
        if (t.op == spv::OpTypeStruct) {
            unsupported(fmt::format("input block {}", m.name(v.id)));
        }
        if (d.builtin) {
            isa::Builtin b = builtin_of(*d.builtin);
            if (b == isa::Builtin::None)
                unsupported(fmt::format("built-in input {}", int(*d.builtin)));
            var.kind = Var::InputRegs;
            var.regs = fresh(n, false);
            input_vregs.insert(input_vregs.end(), var.regs.begin(), var.regs.end());
            IoVarV io;
            io.name = m.name(v.id);
            io.builtin = b;
            io.components = n;
            io.regs_v = var.regs;
            prog_inputs_v.push_back(io);
            return;
        }
        if (!d.location) unsupported(fmt::format("input {} without a location", m.name(v.id)));
        IoVarV io;
        io.name = m.name(v.id);
        io.location = *d.location;
        io.components = per_location_components(var.pointee);
        io.locations = m.location_count(var.pointee);
        io.is_integer = !m.is_float_type(var.pointee);
        io.interp = d.flat || io.is_integer ? isa::kInterpFlat
                    : d.noperspective       ? isa::kInterpLinear
                                            : 0;
        if (d.centroid && io.interp != isa::kInterpFlat) io.interp |= isa::kInterpCentroid;
        if (d.component) unsupported(fmt::format("input {} with a component qualifier", io.name));
        if (stage == Stage::Fragment) {
            var.kind = Var::InputInterp;
            var.location = io.location;
            var.interp = io.interp;
        } else {
            var.kind = Var::InputRegs;
            var.regs = fresh(n, false);
            input_vregs.insert(input_vregs.end(), var.regs.begin(), var.regs.end());
            io.regs_v = var.regs;
        }
        prog_inputs_v.push_back(io);
    }

    void declare_output(const spirv::Variable& v, Var& var, const spirv::Decorations& d_in,
                        uint32_t n) {
        spirv::Decorations d = d_in;
        if (stage == Stage::TessControl) {
            declare_patch_var(v, var, d, true);
            return;
        }
        if (!d.location && !d.builtin) {
            const std::string nm = m.name(v.id);
            if (nm == "gl_FragColor" || nm == "gl_FragData")
                d.location = 0;
            else
                d.location = named_location(opt.output_locations, nm);
        }
        var.kind = Var::Output;
        var.regs = fresh(n, true);
        output_vregs.insert(output_vregs.end(), var.regs.begin(), var.regs.end());
        const spirv::Type& t = m.type(var.pointee);
        if (t.op == spv::OpTypeStruct) {
            // The gl_PerVertex block: one output per built-in member.
            uint32_t at = 0;
            for (uint32_t i = 0; i < t.members.size(); ++i) {
                const uint32_t mn = ncomp(t.members[i]);
                const auto& md = m.member_decorations(var.pointee, i);
                if (md.builtin && builtin_of(*md.builtin) != isa::Builtin::None) {
                    IoVarV io;
                    io.name = m.member_name(var.pointee, i);
                    io.builtin = builtin_of(*md.builtin);
                    io.components = mn;
                    io.regs_v.assign(var.regs.begin() + at, var.regs.begin() + at + mn);
                    prog_outputs_v.push_back(io);
                }
                at += mn;
            }
            return;
        }
        IoVarV io;
        io.name = m.name(v.id);
        if (d.builtin) {
            io.builtin = builtin_of(*d.builtin);
            if (io.builtin == isa::Builtin::None)
                unsupported(fmt::format("built-in output {}", int(*d.builtin)));
        } else {
            if (!d.location) unsupported(fmt::format("output {} without a location", io.name));
            io.location = *d.location;
        }
        io.components = per_location_components(var.pointee);
        io.locations = m.location_count(var.pointee);
        io.is_integer = !m.is_float_type(var.pointee);
        io.regs_v = var.regs;
        prog_outputs_v.push_back(io);
    }

    // IoVars hold virtual registers until allocation.
    struct IoVarV : isa::IoVar {
        std::vector<uint32_t> regs_v;
    };
    std::vector<IoVarV> prog_inputs_v, prog_outputs_v;

    // ---- pointers ----------------------------------------------------------

    Ptr pointer(uint32_t id) {
        auto it = ptrs.find(id);
        if (it != ptrs.end()) return it->second;
        auto v = vars.find(id);
        if (v == vars.end()) unsupported(fmt::format("pointer %{} ({})", id, m.name(id)));
        Ptr p;
        p.var = id;
        p.type = v->second.pointee;
        p.offset = v->second.base;
        p.matrix_stride = v->second.matrix_stride;
        return p;
    }

    void access_chain(const Inst& in) {
        const uint32_t result = in.operand(1);
        const uint32_t base = in.operand(2);
        // Sampler arrays: a constant index selects a slot.
        if (auto v = vars.find(base); v != vars.end() && v->second.kind == Var::Sampler) {
            if (in.num_operands() != 4) unsupported("nested sampler array access");
            auto idx = const_int(in.operand(3));
            if (!idx) unsupported("a sampler array indexed with a non-constant index");
            const spirv::Type& t = m.type(v->second.pointee);
            samplers_by_ptr[result] = SamplerRef{v->second.slot + *idx, m.type(t.elem).elem};
            return;
        }
        Ptr p = pointer(base);
        const Var& var = vars.at(p.var);
        if (var.kind == Var::PatchIn || var.kind == Var::PatchOut) {
            patch_chain(in, p, var);
            ptrs[result] = p;
            return;
        }
        const bool bytes = var.kind == Var::Uniform;
        for (uint32_t i = 3; i < in.num_operands(); ++i) {
            const uint32_t idx_id = in.operand(i);
            const spirv::Type& t = m.type(p.type);
            auto ci = const_int(idx_id);
            if (t.op == spv::OpTypeStruct) {
                if (!ci) unsupported("a struct member chosen at run time");
                if (*ci >= t.members.size()) fail("{}: struct member {} out of range", name, *ci);
                if (bytes) {
                    const auto& md = m.member_decorations(p.type, *ci);
                    if (!md.offset) unsupported("a uniform struct member without an Offset");
                    p.offset += *md.offset;
                    if (md.matrix_stride) p.matrix_stride = *md.matrix_stride;
                    if (md.row_major) unsupported("row-major uniform matrices");
                } else {
                    for (uint32_t j = 0; j < *ci; ++j) p.offset += ncomp(t.members[j]);
                }
                p.type = t.members[*ci];
                continue;
            }
            uint32_t elem = t.elem, stride;
            if (t.op == spv::OpTypeVector || t.op == spv::OpTypeMatrix ||
                t.op == spv::OpTypeArray || t.op == spv::OpTypeRuntimeArray) {
                if (bytes) {
                    if (t.op == spv::OpTypeVector)
                        stride = 4;
                    else if (t.op == spv::OpTypeMatrix)
                        stride = p.matrix_stride;
                    else if (var.loose) {
                        stride = var.array_stride;
                    } else {
                        auto as = m.decorations(p.type).array_stride;
                        if (!as) unsupported("a uniform array without an ArrayStride");
                        stride = *as;
                    }
                } else {
                    stride = ncomp(elem);
                }
            } else {
                unsupported(fmt::format("access chain into type op {}", int(t.op)));
            }
            if (ci)
                p.offset += *ci * stride;
            else
                p.dyn.emplace_back(scalar(idx_id), stride);
            p.type = elem;
        }
        ptrs[result] = p;
    }
    std::unordered_map<uint32_t, SamplerRef> samplers_by_ptr;

    // Dwords between elements of an array in patch memory: one location per
    // element's location, or one dword for the packed tessellation levels.
    uint32_t patch_stride(uint32_t elem, const Var& var) {
        return var.packed ? ncomp(elem) : m.location_count(elem) * 4;
    }

    static uint32_t builtin_slot(spv::BuiltIn b) {
        if (b == spv::BuiltInPosition) return isa::kPatchPositionSlot;
        if (b == spv::BuiltInPointSize) return isa::kPatchPointSizeSlot;
        return UINT32_MAX;
    }

    void patch_chain(const Inst& in, Ptr& p, const Var& var) {
        for (uint32_t i = 3; i < in.num_operands(); ++i) {
            const uint32_t idx_id = in.operand(i);
            const spirv::Type& t = m.type(p.type);
            auto ci = const_int(idx_id);
            uint32_t stride = 1;
            if (t.op == spv::OpTypeStruct) {
                if (!ci || *ci >= t.members.size())
                    unsupported("a gl_PerVertex member chosen at run time");
                const auto& md = m.member_decorations(p.type, *ci);
                const uint32_t slot = md.builtin ? builtin_slot(*md.builtin) : UINT32_MAX;
                if (slot == UINT32_MAX)
                    unsupported(fmt::format("gl_PerVertex member {} in a tessellation stage",
                                            m.member_name(p.type, *ci)));
                p.offset += slot;
                p.type = t.members[*ci];
                continue;
            }
            if (t.op == spv::OpTypeArray && var.per_vertex && p.type == var.pointee)
                stride = isa::kPatchVertexDwords;
            else if (t.op == spv::OpTypeArray)
                stride = patch_stride(t.elem, var);
            else if (t.op == spv::OpTypeMatrix)
                stride = 4;
            else if (t.op == spv::OpTypeVector)
                stride = 1;
            else
                unsupported(fmt::format("access chain into type op {}", int(t.op)));
            if (ci)
                p.offset += *ci * stride;
            else
                p.dyn.emplace_back(scalar(idx_id), stride);
            p.type = t.elem;
        }
    }

    // The patch-memory dword of every scalar of a value of `type` at `base`
    // (UINT32_MAX for gl_PerVertex members that have no place there).
    void patch_offsets(uint32_t type, uint32_t base, const Var& var, bool vertex_level,
                       std::vector<uint32_t>& out) {
        const spirv::Type& t = m.type(type);
        switch (t.op) {
            case spv::OpTypeBool:
            case spv::OpTypeInt:
            case spv::OpTypeFloat:
                out.push_back(base);
                return;
            case spv::OpTypeVector:
                for (uint32_t i = 0; i < t.count; ++i) out.push_back(base + i);
                return;
            case spv::OpTypeMatrix:
                for (uint32_t c = 0; c < t.count; ++c)
                    patch_offsets(t.elem, base + 4 * c, var, false, out);
                return;
            case spv::OpTypeArray: {
                const uint32_t stride =
                    vertex_level ? isa::kPatchVertexDwords : patch_stride(t.elem, var);
                for (uint32_t e = 0; e < t.count; ++e)
                    patch_offsets(t.elem, base + e * stride, var, false, out);
                return;
            }
            case spv::OpTypeStruct:
                for (uint32_t i = 0; i < t.members.size(); ++i) {
                    const auto& md = m.member_decorations(type, i);
                    const uint32_t slot = md.builtin ? builtin_slot(*md.builtin) : UINT32_MAX;
                    if (slot == UINT32_MAX)
                        out.insert(out.end(), ncomp(t.members[i]), UINT32_MAX);
                    else
                        patch_offsets(t.members[i], base + slot, var, false, out);
                }
                return;
            default:
                unsupported("a tessellation input or output of this type");
        }
    }

    // The dynamic part of a pointer as one register (0 when there is none).
    uint32_t dynamic_index(const Ptr& p) {
        uint32_t sum = kNone;
        for (auto [reg, stride] : p.dyn) {
            uint32_t term = stride == 1 ? reg : emit(Op::IMUL, reg, k(stride));
            sum = sum == kNone ? term : emit(Op::IADD, sum, term);
        }
        return sum;
    }

    void uniform_offsets(uint32_t type, uint32_t base, uint32_t mstride,
                         std::vector<uint32_t>& out) {
        const spirv::Type& t = m.type(type);
        switch (t.op) {
            case spv::OpTypeBool:
            case spv::OpTypeInt:
            case spv::OpTypeFloat:
                out.push_back(base);
                return;
            case spv::OpTypeVector:
                for (uint32_t i = 0; i < t.count; ++i) out.push_back(base + 4 * i);
                return;
            case spv::OpTypeMatrix: {
                const uint32_t rows = m.type(t.elem).count;
                for (uint32_t c = 0; c < t.count; ++c)
                    for (uint32_t r = 0; r < rows; ++r) out.push_back(base + c * mstride + 4 * r);
                return;
            }
            case spv::OpTypeArray: {
                auto as = m.decorations(type).array_stride;
                if (!as && loose_stride) as = loose_stride;
                if (!as) unsupported("a uniform array without an ArrayStride");
                for (uint32_t e = 0; e < t.count; ++e)
                    uniform_offsets(t.elem, base + e * *as, mstride, out);
                return;
            }
            case spv::OpTypeStruct:
                for (uint32_t i = 0; i < t.members.size(); ++i) {
                    const auto& md = m.member_decorations(type, i);
                    uniform_offsets(t.members[i], base + md.offset.value_or(0),
                                    md.matrix_stride.value_or(16), out);
                }
                return;
            default:
                unsupported("a uniform of this type");
        }
    }

    uint32_t loose_stride = 0;  // the array stride of the loose uniform being loaded

    Val load(const Ptr& p, uint32_t result_type) {
        const Var& var = vars.at(p.var);
        loose_stride = var.loose ? var.array_stride : 0;
        const uint32_t n = ncomp(p.type);
        Val out;
        switch (var.kind) {
            case Var::Regs:
            case Var::Output: {
                if (!p.dyn.empty()) unsupported("dynamic indexing of this variable");
                for (uint32_t i = 0; i < n; ++i)
                    out.r.push_back(emit(Op::MOV, var.regs.at(p.offset + i)));
                return out;
            }
            case Var::InputRegs: {
                if (!p.dyn.empty()) unsupported("dynamic indexing of a vertex input");
                for (uint32_t i = 0; i < n; ++i) out.r.push_back(var.regs.at(p.offset + i));
                return out;
            }
            case Var::RegArray: {
                uint32_t idx = dynamic_index(p);
                if (idx == kNone) idx = k(0);
                for (uint32_t i = 0; i < n; ++i) {
                    VInstr in;
                    in.op = Op::LDR;
                    in.dst = vreg();
                    in.src = {idx, kNone, kNone};
                    in.array = var.array;
                    in.imm = p.offset + i;
                    code.push_back(in);
                    out.r.push_back(in.dst);
                }
                return out;
            }
            case Var::Uniform: {
                std::vector<uint32_t> offs;
                uniform_offsets(p.type, p.offset, p.matrix_stride, offs);
                uint32_t idx = dynamic_index(p);
                const bool is_bool = m.is_bool_type(result_type);
                for (uint32_t off : offs) {
                    VInstr in;
                    in.op = Op::LDU;
                    in.dst = vreg();
                    in.imm = off;
                    in.flags = static_cast<uint8_t>(var.block << 1);
                    if (idx != kNone) {
                        in.flags |= isa::kLduIndexed;
                        in.src[0] = idx;
                    }
                    code.push_back(in);
                    if (off < 0x7fff0000u && var.block == 0)
                        prog.uniform_bytes = std::max(prog.uniform_bytes, off + 4);
                    out.r.push_back(is_bool ? emit(Op::INE, in.dst, k(0)) : in.dst);
                }
                return out;
            }
            case Var::InputInterp: {
                if (!p.dyn.empty()) unsupported("dynamic indexing of a fragment input");
                const uint32_t per_loc = per_location_components(vars.at(p.var).pointee);
                for (uint32_t i = 0; i < n; ++i) {
                    const uint32_t flat = p.offset + i;
                    const uint32_t slot = (var.location + flat / per_loc) * 4 + flat % per_loc;
                    VInstr in;
                    in.op = Op::IPA;
                    in.dst = vreg();
                    in.imm = slot;
                    in.flags = var.interp;
                    code.push_back(in);
                    out.r.push_back(in.dst);
                }
                return out;
            }
            case Var::PatchIn:
            case Var::PatchOut: {
                std::vector<uint32_t> offs;
                patch_offsets(p.type, p.offset, var, var.per_vertex && p.type == var.pointee, offs);
                uint32_t idx = dynamic_index(p);
                if (idx == kNone) idx = k(0);
                for (uint32_t off : offs) {
                    if (off == UINT32_MAX) {
                        out.r.push_back(k(0));
                        continue;
                    }
                    VInstr in;
                    in.op = var.kind == Var::PatchIn ? Op::LDPI : Op::LDPO;
                    in.dst = vreg();
                    in.src = {idx, kNone, kNone};
                    in.imm = off;
                    code.push_back(in);
                    out.r.push_back(in.dst);
                }
                return out;
            }
            case Var::Sampler:
                unsupported("loading a sampler as a value");
        }
        return out;
    }

    void store(const Ptr& p, const Val& v) {
        Var& var = vars.at(p.var);
        switch (var.kind) {
            case Var::Regs:
            case Var::Output:
                if (!p.dyn.empty()) unsupported("dynamic indexing of this variable");
                for (size_t i = 0; i < v.r.size(); ++i) mov(var.regs.at(p.offset + i), v.r[i]);
                if (var.kind == Var::Output && stage == Stage::Fragment)
                    note_fragment_output(p.var);
                return;
            case Var::RegArray: {
                uint32_t idx = dynamic_index(p);
                if (idx == kNone) idx = k(0);
                for (size_t i = 0; i < v.r.size(); ++i) {
                    VInstr in;
                    in.op = Op::STR;
                    in.src = {idx, v.r[i], kNone};
                    in.array = var.array;
                    in.imm = p.offset + static_cast<uint32_t>(i);
                    code.push_back(in);
                }
                return;
            }
            case Var::PatchOut: {
                std::vector<uint32_t> offs;
                patch_offsets(p.type, p.offset, var, var.per_vertex && p.type == var.pointee, offs);
                uint32_t idx = dynamic_index(p);
                if (idx == kNone) idx = k(0);
                for (size_t i = 0; i < offs.size() && i < v.r.size(); ++i) {
                    if (offs[i] == UINT32_MAX) continue;
                    VInstr in;
                    in.op = Op::STPO;
                    in.src = {idx, v.r[i], kNone};
                    in.imm = offs[i];
                    code.push_back(in);
                }
                return;
            }
            default:
                unsupported("storing to an input or uniform");
        }
    }

    void note_fragment_output(uint32_t var) {
        const auto& d = m.decorations(var);
        if (d.builtin && *d.builtin == spv::BuiltInFragDepth) prog.writes_depth = true;
    }

    // ---- control flow --------------------------------------------------------

    void allocate_phis() {
        for (const auto& b : m.blocks())
            for (const auto& in : b.insts)
                if (in.op == spv::OpPhi) {
                    Val v;
                    v.r = fresh(ncomp(in.operand(0)), true);
                    set(in.operand(1), std::move(v));
                }
    }

    // Moves for the phis of `to` along the edge from `from`, as one parallel copy.
    void phi_moves(uint32_t from, uint32_t to) {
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

    enum class Edge { Normal, Break, Continue, Back };
    Edge classify(uint32_t target, uint32_t stop) {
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
    bool take_edge(uint32_t from, uint32_t target, uint32_t stop, uint32_t cond) {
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

    void walk(uint32_t label, uint32_t stop) {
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
    uint32_t terminate(const spirv::Block& b, uint32_t stop) {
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

    void arm(uint32_t from, uint32_t target, uint32_t stop) {
        if (take_edge(from, target, stop, ktrue())) return;
        if (target == stop) return;
        walk(target, stop);
    }

    uint32_t emit_loop(const spirv::Block& h) {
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

    // ---- instructions ----------------------------------------------------

    Val cw1(Op op, const Val& a) {
        Val out;
        for (uint32_t r : a.r) out.r.push_back(emit(op, r));
        return out;
    }
    Val cw2(Op op, const Val& a, const Val& b) {
        Val out;
        for (size_t i = 0; i < a.r.size(); ++i)
            out.r.push_back(emit(op, a.r[i], b.r.size() == 1 ? b.r[0] : b.r.at(i)));
        return out;
    }
    Val cw2_swapped(Op op, const Val& a, const Val& b) { return cw2(op, b, a); }
    Val cw3(Op op, const Val& a, const Val& b, const Val& c) {
        Val out;
        for (size_t i = 0; i < a.r.size(); ++i)
            out.r.push_back(emit(op, a.r[i], b.r.size() == 1 ? b.r[0] : b.r.at(i),
                                 c.r.size() == 1 ? c.r[0] : c.r.at(i)));
        return out;
    }
    Val nots(const Val& a) { return cw1(Op::NOT, a); }

    uint32_t dot(const std::vector<uint32_t>& a, const std::vector<uint32_t>& b) {
        uint32_t acc = fmul(a.at(0), b.at(0));
        for (size_t i = 1; i < a.size(); ++i) acc = fmad(a[i], b.at(i), acc);
        return acc;
    }

    // Column c of a matrix value with `rows` rows.
    static std::vector<uint32_t> column(const Val& mat, uint32_t c, uint32_t rows) {
        return std::vector<uint32_t>(mat.r.begin() + c * rows, mat.r.begin() + (c + 1) * rows);
    }

    // Scalar offset of a composite member path (OpCompositeExtract/Insert).
    std::pair<uint32_t, uint32_t> composite_path(uint32_t type, const Inst& in, uint32_t first) {
        uint32_t off = 0;
        for (uint32_t i = first; i < in.num_operands(); ++i) {
            const uint32_t idx = in.operand(i);
            const spirv::Type& t = m.type(type);
            if (t.op == spv::OpTypeStruct) {
                for (uint32_t j = 0; j < idx; ++j) off += ncomp(t.members[j]);
                type = t.members.at(idx);
            } else {
                off += idx * ncomp(t.elem);
                type = t.elem;
            }
        }
        return {off, type};
    }

    void body(const spirv::Block& b) {
        for (size_t i = 0; i + 1 < b.insts.size(); ++i) {
            cur = &b.insts[i];
            instruction(b.insts[i]);
        }
    }

    void instruction(const Inst& in) {
        using namespace spv;
        auto rt = [&] { return in.operand(0); };
        auto rid = [&] { return in.operand(1); };
        auto arg = [&](uint32_t i) -> const Val& { return value(in.operand(2 + i)); };
        auto result = [&](Val v) { set(rid(), std::move(v)); };
        switch (in.op) {
            case OpPhi:
                return;  // handled on the incoming edges
            case OpControlBarrier:
            case OpMemoryBarrier:
                // Every invocation of a patch runs in one warp, in lockstep, and
                // patch memory is written in program order: barrier() has
                // nothing left to order. GLSL allows it only in a control
                // shader's main, outside control flow.
                if (stage == Stage::TessControl) return;
                unsupported("a barrier outside a tessellation control shader");
            case OpVariable:
                return;
            case OpUndef: {
                Val v;
                for (uint32_t i = 0; i < ncomp(rt()); ++i) v.r.push_back(k(0));
                return result(v);
            }
            case OpLoad: {
                const uint32_t p = in.operand(2);
                if (auto s = samplers_by_ptr.find(p); s != samplers_by_ptr.end()) {
                    samplers[rid()] = s->second;
                    return;
                }
                if (auto v = vars.find(p); v != vars.end() && v->second.kind == Var::Sampler) {
                    samplers[rid()] = SamplerRef{v->second.slot, m.type(v->second.pointee).elem};
                    return;
                }
                return result(load(pointer(p), rt()));
            }
            case OpStore:
                store(pointer(in.operand(0)), value(in.operand(1)));
                return;
            case OpCopyMemory: {
                Ptr dst = pointer(in.operand(0)), src = pointer(in.operand(1));
                store(dst, load(src, src.type));
                return;
            }
            case OpAccessChain:
            case OpInBoundsAccessChain:
                access_chain(in);
                return;
            case OpCopyObject:
                return result(arg(0));
            case OpBitcast:
            case OpFConvert:
            case OpSConvert:
            case OpUConvert:
                return result(arg(0));
            case OpCompositeConstruct: {
                Val v;
                for (uint32_t i = 2; i < in.num_operands(); ++i) {
                    const Val& part = value(in.operand(i));
                    v.r.insert(v.r.end(), part.r.begin(), part.r.end());
                }
                return result(v);
            }
            case OpCompositeExtract: {
                const uint32_t comp = in.operand(2);
                auto [off, type] = composite_path(m.result_type(comp), in, 3);
                const Val& c = value(comp);
                Val v;
                v.r.assign(c.r.begin() + off, c.r.begin() + off + ncomp(type));
                return result(v);
            }
            case OpCompositeInsert: {
                const Val& obj = value(in.operand(2));
                const uint32_t comp = in.operand(3);
                auto [off, type] = composite_path(m.result_type(comp), in, 4);
                Val v = value(comp);
                for (size_t i = 0; i < obj.r.size(); ++i) v.r.at(off + i) = obj.r[i];
                return result(v);
            }
            case OpVectorShuffle: {
                const Val& a = arg(0);
                const Val& bb = arg(1);
                Val v;
                for (uint32_t i = 4; i < in.num_operands(); ++i) {
                    uint32_t c = in.operand(i);
                    if (c == 0xffffffffu)
                        v.r.push_back(k(0));
                    else
                        v.r.push_back(c < a.r.size() ? a.r[c] : bb.r.at(c - a.r.size()));
                }
                return result(v);
            }
            case OpVectorExtractDynamic: {
                const Val& vec = arg(0);
                const uint32_t idx = scalar(in.operand(3));
                uint32_t r = vec.r[0];
                for (uint32_t i = 1; i < vec.r.size(); ++i)
                    r = sel(emit(Op::IEQ, idx, k(i)), vec.r[i], r);
                return result(Val{{r}});
            }
            case OpVectorInsertDynamic: {
                const Val& vec = arg(0);
                const uint32_t comp = scalar(in.operand(3));
                const uint32_t idx = scalar(in.operand(4));
                Val v;
                for (uint32_t i = 0; i < vec.r.size(); ++i)
                    v.r.push_back(sel(emit(Op::IEQ, idx, k(i)), comp, vec.r[i]));
                return result(v);
            }
            case OpFAdd:
                return result(cw2(Op::FADD, arg(0), arg(1)));
            case OpFSub:
                return result(cw2(Op::FSUB, arg(0), arg(1)));
            case OpFMul:
                return result(cw2(Op::FMUL, arg(0), arg(1)));
            case OpFDiv: {
                const Val& a = arg(0);
                const Val& d = arg(1);
                Val v;
                for (size_t i = 0; i < a.r.size(); ++i)
                    v.r.push_back(fmul(a.r[i], emit(Op::RCP, d.r.at(i))));
                return result(v);
            }
            case OpFMod:
            case OpFRem: {
                // mod: x - y * floor(x / y); rem: x - y * trunc(x / y).
                const Val& a = arg(0);
                const Val& d = arg(1);
                Val v;
                for (size_t i = 0; i < a.r.size(); ++i) {
                    uint32_t q = fmul(a.r[i], emit(Op::RCP, d.r.at(i)));
                    q = emit(in.op == OpFMod ? Op::FFLOOR : Op::FTRUNC, q);
                    v.r.push_back(fsub(a.r[i], fmul(d.r[i], q)));
                }
                return result(v);
            }
            case OpFNegate:
                return result(cw1(Op::FNEG, arg(0)));
            case OpIAdd:
                return result(cw2(Op::IADD, arg(0), arg(1)));
            case OpISub:
                return result(cw2(Op::ISUB, arg(0), arg(1)));
            case OpIMul:
                return result(cw2(Op::IMUL, arg(0), arg(1)));
            case OpSDiv:
                return result(cw2(Op::IDIV, arg(0), arg(1)));
            case OpUDiv:
                return result(cw2(Op::UDIV, arg(0), arg(1)));
            case OpSRem:
                return result(cw2(Op::IREM, arg(0), arg(1)));
            case OpSMod:
                return result(cw2(Op::IMOD, arg(0), arg(1)));
            case OpUMod:
                return result(cw2(Op::UMOD, arg(0), arg(1)));
            case OpSNegate:
                return result(cw1(Op::INEG, arg(0)));
            case OpNot:
                return result(cw1(Op::NOT, arg(0)));
            case OpBitwiseAnd:
                return result(cw2(Op::AND, arg(0), arg(1)));
            case OpBitwiseOr:
                return result(cw2(Op::OR, arg(0), arg(1)));
            case OpBitwiseXor:
                return result(cw2(Op::XOR, arg(0), arg(1)));
            case OpShiftLeftLogical:
                return result(cw2(Op::SHL, arg(0), arg(1)));
            case OpShiftRightLogical:
                return result(cw2(Op::SHR, arg(0), arg(1)));
            case OpShiftRightArithmetic:
                return result(cw2(Op::ASR, arg(0), arg(1)));
            case OpLogicalAnd:
                return result(cw2(Op::AND, arg(0), arg(1)));
            case OpLogicalOr:
                return result(cw2(Op::OR, arg(0), arg(1)));
            case OpLogicalNot:
                return result(cw1(Op::NOT, arg(0)));
            case OpLogicalEqual:
                return result(cw2(Op::IEQ, arg(0), arg(1)));
            case OpLogicalNotEqual:
                return result(cw2(Op::INE, arg(0), arg(1)));
            case OpSelect: {
                const Val& c = arg(0);
                const Val& a = arg(1);
                const Val& bb = arg(2);
                Val v;
                for (size_t i = 0; i < a.r.size(); ++i)
                    v.r.push_back(sel(c.r.size() == 1 ? c.r[0] : c.r.at(i), a.r[i], bb.r.at(i)));
                return result(v);
            }
            case OpIEqual:
                return result(cw2(Op::IEQ, arg(0), arg(1)));
            case OpINotEqual:
                return result(cw2(Op::INE, arg(0), arg(1)));
            case OpSLessThan:
                return result(cw2(Op::ILT, arg(0), arg(1)));
            case OpSLessThanEqual:
                return result(cw2(Op::ILE, arg(0), arg(1)));
            case OpSGreaterThan:
                return result(cw2_swapped(Op::ILT, arg(0), arg(1)));
            case OpSGreaterThanEqual:
                return result(cw2_swapped(Op::ILE, arg(0), arg(1)));
            case OpULessThan:
                return result(cw2(Op::ULT, arg(0), arg(1)));
            case OpULessThanEqual:
                return result(cw2(Op::ULE, arg(0), arg(1)));
            case OpUGreaterThan:
                return result(cw2_swapped(Op::ULT, arg(0), arg(1)));
            case OpUGreaterThanEqual:
                return result(cw2_swapped(Op::ULE, arg(0), arg(1)));
            case OpFOrdEqual:
                return result(cw2(Op::FEQ, arg(0), arg(1)));
            case OpFOrdLessThan:
                return result(cw2(Op::FLT, arg(0), arg(1)));
            case OpFOrdLessThanEqual:
                return result(cw2(Op::FLE, arg(0), arg(1)));
            case OpFOrdGreaterThan:
                return result(cw2(Op::FGT, arg(0), arg(1)));
            case OpFOrdGreaterThanEqual:
                return result(cw2(Op::FGE, arg(0), arg(1)));
            case OpFOrdNotEqual:
                return result(
                    cw2(Op::OR, cw2(Op::FLT, arg(0), arg(1)), cw2(Op::FGT, arg(0), arg(1))));
            case OpFUnordNotEqual:
                return result(cw2(Op::FNE, arg(0), arg(1)));
            case OpFUnordEqual:
                return result(
                    cw2(Op::OR, cw2(Op::FEQ, arg(0), arg(1)), cw2(Op::FUNORD, arg(0), arg(1))));
            case OpFUnordLessThan:
                return result(nots(cw2(Op::FGE, arg(0), arg(1))));
            case OpFUnordLessThanEqual:
                return result(nots(cw2(Op::FGT, arg(0), arg(1))));
            case OpFUnordGreaterThan:
                return result(nots(cw2(Op::FLE, arg(0), arg(1))));
            case OpFUnordGreaterThanEqual:
                return result(nots(cw2(Op::FLT, arg(0), arg(1))));
            case OpIsNan:
                return result(cw1(Op::FISNAN, arg(0)));
            case OpIsInf:
                return result(cw1(Op::FISINF, arg(0)));
            case OpAny:
            case OpAll: {
                const Val& a = arg(0);
                uint32_t r = a.r[0];
                for (size_t i = 1; i < a.r.size(); ++i)
                    r = emit(in.op == OpAny ? Op::OR : Op::AND, r, a.r[i]);
                return result(Val{{r}});
            }
            case OpDot:
                return result(Val{{dot(arg(0).r, arg(1).r)}});
            case OpVectorTimesScalar:
            case OpMatrixTimesScalar:
                return result(cw2(Op::FMUL, arg(0), arg(1)));
            case OpMatrixTimesVector: {
                const Val& mat = arg(0);
                const Val& vec = arg(1);
                const uint32_t cols = static_cast<uint32_t>(vec.r.size());
                const uint32_t rows = static_cast<uint32_t>(mat.r.size()) / cols;
                Val v;
                for (uint32_t r = 0; r < rows; ++r) {
                    uint32_t acc = fmul(mat.r[r], vec.r[0]);
                    for (uint32_t c = 1; c < cols; ++c)
                        acc = fmad(mat.r[c * rows + r], vec.r[c], acc);
                    v.r.push_back(acc);
                }
                return result(v);
            }
            case OpVectorTimesMatrix: {
                const Val& vec = arg(0);
                const Val& mat = arg(1);
                const uint32_t rows = static_cast<uint32_t>(vec.r.size());
                const uint32_t cols = static_cast<uint32_t>(mat.r.size()) / rows;
                Val v;
                for (uint32_t c = 0; c < cols; ++c) v.r.push_back(dot(vec.r, column(mat, c, rows)));
                return result(v);
            }
            case OpMatrixTimesMatrix: {
                const Val& a = arg(0);
                const Val& bm = arg(1);
                const spirv::Type& ta = m.type(m.result_type(in.operand(2)));
                const uint32_t rows = m.type(ta.elem).count;
                const uint32_t inner = ta.count;
                const uint32_t cols = static_cast<uint32_t>(bm.r.size()) / inner;
                Val v;
                for (uint32_t c = 0; c < cols; ++c) {
                    for (uint32_t r = 0; r < rows; ++r) {
                        uint32_t acc = fmul(a.r[r], bm.r[c * inner]);
                        for (uint32_t j = 1; j < inner; ++j)
                            acc = fmad(a.r[j * rows + r], bm.r[c * inner + j], acc);
                        v.r.push_back(acc);
                    }
                }
                return result(v);
            }
            case OpOuterProduct: {
                const Val& a = arg(0);
                const Val& bb = arg(1);
                Val v;
                for (uint32_t c = 0; c < bb.r.size(); ++c)
                    for (uint32_t r = 0; r < a.r.size(); ++r) v.r.push_back(fmul(a.r[r], bb.r[c]));
                return result(v);
            }
            case OpTranspose: {
                const Val& a = arg(0);
                const spirv::Type& t = m.type(m.result_type(in.operand(2)));
                const uint32_t cols = t.count, rows = m.type(t.elem).count;
                Val v;
                for (uint32_t r = 0; r < rows; ++r)
                    for (uint32_t c = 0; c < cols; ++c) v.r.push_back(a.r[c * rows + r]);
                return result(v);
            }
            case OpConvertFToS:
                return result(cw1(Op::F2I, arg(0)));
            case OpConvertFToU:
                return result(cw1(Op::F2U, arg(0)));
            case OpConvertSToF:
                return result(cw1(Op::I2F, arg(0)));
            case OpConvertUToF:
                return result(cw1(Op::U2F, arg(0)));
            case OpDPdx:
            case OpDPdxCoarse:
                prog.uses_derivatives = true;
                return result(cw1(Op::DDX, arg(0)));
            case OpDPdy:
            case OpDPdyCoarse:
                prog.uses_derivatives = true;
                return result(cw1(Op::DDY, arg(0)));
            case OpDPdxFine: {
                prog.uses_derivatives = true;
                Val v;
                for (uint32_t r : arg(0).r)
                    v.r.push_back(emit(Op::DDX, r, kNone, kNone, isa::kDerivFine));
                return result(v);
            }
            case OpDPdyFine: {
                prog.uses_derivatives = true;
                Val v;
                for (uint32_t r : arg(0).r)
                    v.r.push_back(emit(Op::DDY, r, kNone, kNone, isa::kDerivFine));
                return result(v);
            }
            case OpFwidth:
            case OpFwidthCoarse:
            case OpFwidthFine: {
                prog.uses_derivatives = true;
                const uint8_t f = in.op == OpFwidthFine ? isa::kDerivFine : 0;
                Val v;
                for (uint32_t r : arg(0).r)
                    v.r.push_back(fadd(emit(Op::FABS, emit(Op::DDX, r, kNone, kNone, f)),
                                       emit(Op::FABS, emit(Op::DDY, r, kNone, kNone, f))));
                return result(v);
            }
            case OpDemoteToHelperInvocation:
                control(Op::KILL, ktrue());
                prog.discards = true;
                return;
            case OpSampledImage:
                samplers[rid()] = sampler_of(in.operand(2));
                return;
            case OpImage:
                samplers[rid()] = sampler_of(in.operand(2));
                return;
            case OpImageSampleImplicitLod:
            case OpImageSampleExplicitLod:
            case OpImageSampleDrefImplicitLod:
            case OpImageSampleDrefExplicitLod:
            case OpImageSampleProjImplicitLod:
            case OpImageSampleProjExplicitLod:
            case OpImageSampleProjDrefImplicitLod:
            case OpImageSampleProjDrefExplicitLod:
            case OpImageFetch:
                return result(texture(in));
            case OpImageQuerySizeLod:
            case OpImageQuerySize:
                return result(texture_size(in));
            case OpExtInst: {
                if (in.operand(2) != m.glsl_std_450())
                    unsupported("an extended instruction set other than GLSL.std.450");
                return result(glsl(in));
            }
            case OpFunctionCall:
                unsupported("a function call the optimizer did not inline");
            default:
                unsupported(fmt::format("SPIR-V instruction {}", int(in.op)));
        }
    }

    SamplerRef sampler_of(uint32_t id) {
        auto it = samplers.find(id);
        if (it == samplers.end()) unsupported(fmt::format("image operand %{}", id));
        return it->second;
    }

    Val texture(const Inst& in) {
        using namespace spv;
        const SamplerRef s = sampler_of(in.operand(2));
        const spirv::Type& img = m.type(s.image_type);
        VTex t;
        t.op.slot = static_cast<uint8_t>(s.slot);
        switch (img.dim) {
            case Dim2D:
                t.op.dim = img.arrayed ? isa::TexOperands::D2Array : isa::TexOperands::D2;
                break;
            case DimCube:
                if (img.arrayed) unsupported("cube map arrays");
                t.op.dim = isa::TexOperands::Cube;
                break;
            case Dim3D:
                t.op.dim = isa::TexOperands::D3;
                break;
            default:
                unsupported(fmt::format("texture dimension {}", int(img.dim)));
        }
        const bool dref =
            in.op == OpImageSampleDrefImplicitLod || in.op == OpImageSampleDrefExplicitLod ||
            in.op == OpImageSampleProjDrefImplicitLod || in.op == OpImageSampleProjDrefExplicitLod;
        const bool proj =
            in.op == OpImageSampleProjImplicitLod || in.op == OpImageSampleProjExplicitLod ||
            in.op == OpImageSampleProjDrefImplicitLod || in.op == OpImageSampleProjDrefExplicitLod;
        const bool fetch = in.op == OpImageFetch;
        t.op.proj = proj;
        t.op.shadow = dref;
        uint32_t ncoords = t.op.dim == isa::TexOperands::D2 ? 2 : 3;
        if (proj) ++ncoords;
        const Val& coord = value(in.operand(3));
        if (coord.r.size() < ncoords) unsupported("texture coordinates with too few components");
        t.coord.assign(coord.r.begin(), coord.r.begin() + ncoords);
        if (proj && coord.r.size() > ncoords)
            t.coord.back() = coord.r.back();  // q is the last component
        uint32_t next = 4;
        uint32_t dref_reg = kNone;
        if (dref) dref_reg = scalar(in.operand(next++));
        uint32_t mask = next < in.num_operands() ? in.operand(next++) : 0;
        t.op.lod = fetch ? isa::TexOperands::Fetch : isa::TexOperands::Implicit;
        uint32_t lodbias = kNone;
        std::vector<uint32_t> ddx, ddy;
        if (mask & ImageOperandsBiasMask) {
            lodbias = scalar(in.operand(next++));
            t.op.lod = isa::TexOperands::Bias;
        }
        if (mask & ImageOperandsLodMask) {
            lodbias = scalar(in.operand(next++));
            t.op.lod = fetch ? isa::TexOperands::Fetch : isa::TexOperands::Explicit;
        }
        if (mask & ImageOperandsGradMask) {
            ddx = value(in.operand(next++)).r;
            ddy = value(in.operand(next++)).r;
            t.op.lod = isa::TexOperands::Grad;
        }
        if (mask & ImageOperandsConstOffsetMask) {
            const spirv::Constant* c = m.constant(in.operand(next++));
            if (!c) unsupported("a non-constant texel offset");
            for (size_t i = 0; i < c->scalars.size() && i < 3; ++i)
                t.op.offset[i] = static_cast<int8_t>(int32_t(c->scalars[i]));
        }
        if (mask & ImageOperandsSampleMask) {
            // texelFetch(sampler2DMS, p, sample): the sample index takes the
            // level's place (a multisample texture has one level).
            if (!img.multisampled || !fetch)
                unsupported("a sample operand outside texelFetch of a multisample texture");
            lodbias = scalar(in.operand(next++));
        }
        if (mask & ~(ImageOperandsBiasMask | ImageOperandsLodMask | ImageOperandsGradMask |
                     ImageOperandsConstOffsetMask | ImageOperandsSampleMask))
            unsupported("texture operands other than bias, lod, grad, constant offsets and sample");
        if (fetch && lodbias == kNone) lodbias = k(0);
        if (lodbias != kNone) t.extra.push_back(lodbias);
        if (dref_reg != kNone) t.extra.push_back(dref_reg);
        t.extra.insert(t.extra.end(), ddx.begin(), ddx.end());
        t.extra.insert(t.extra.end(), ddy.begin(), ddy.end());
        if (t.op.lod == isa::TexOperands::Implicit || t.op.lod == isa::TexOperands::Bias)
            prog.uses_derivatives = true;
        Val out;
        for (int c = 0; c < 4; ++c) {
            t.dst[size_t(c)] = vreg();
            out.r.push_back(t.dst[size_t(c)]);
        }
        VInstr vi;
        vi.op = Op::TEX;
        vi.tex = static_cast<int32_t>(texs.size());
        texs.push_back(std::move(t));
        code.push_back(vi);
        note_sampler(s, texs.back().op);
        if (ncomp(in.operand(0)) == 1) out.r.resize(1);
        return out;
    }

    Val texture_size(const Inst& in) {
        const SamplerRef s = sampler_of(in.operand(2));
        VTex t;
        t.op.slot = static_cast<uint8_t>(s.slot);
        t.extra.push_back(in.op == spv::OpImageQuerySizeLod ? scalar(in.operand(3)) : k(0));
        Val out;
        for (int c = 0; c < 2; ++c) {
            t.dst[size_t(c)] = vreg();
            out.r.push_back(t.dst[size_t(c)]);
        }
        t.dst[2] = t.dst[3] = t.dst[0];
        VInstr vi;
        vi.op = Op::TXS;
        vi.tex = static_cast<int32_t>(texs.size());
        texs.push_back(std::move(t));
        code.push_back(vi);
        out.r.resize(ncomp(in.operand(0)), out.r[0]);
        return out;
    }

    void note_sampler(const SamplerRef& s, const isa::TexOperands& op) {
        for (const auto& u : prog.samplers)
            if (u.slot == s.slot) return;
        prog.samplers.push_back({s.slot, op.dim, op.shadow});
    }

    // ---- GLSL.std.450 --------------------------------------------------------

    static constexpr float kPi = std::numbers::pi_v<float>;

    // atan of t in [0, 1]: an odd polynomial, maximum error about 1e-5 radians.
    uint32_t atan_poly(uint32_t t) {
        const float c[6] = {0.9999793128310355f,  -0.3326756418091246f, 0.1938924977115610f,
                            -0.1173503194786851f, 0.0536813784310406f,  -0.0121323213173444f};
        uint32_t t2 = fmul(t, t);
        uint32_t p = fmad(t2, kf(c[5]), kf(c[4]));
        for (int i = 3; i >= 0; --i) p = fmad(t2, p, kf(c[i]));
        return fmul(t, p);
    }
    // The magnitude of a with the sign of s.
    uint32_t copysign(uint32_t a, uint32_t s) {
        return emit(Op::OR, emit(Op::AND, a, k(0x7fffffffu)), emit(Op::AND, s, k(0x80000000u)));
    }
    uint32_t atan2(uint32_t y, uint32_t x) {
        uint32_t ax = emit(Op::FABS, x), ay = emit(Op::FABS, y);
        uint32_t mx = emit(Op::FMAX, ax, ay), mn = emit(Op::FMIN, ax, ay);
        uint32_t t = fmul(mn, emit(Op::RCP, mx));
        t = sel(emit(Op::FEQ, mx, kf(0)), kf(0), t);
        uint32_t p = atan_poly(t);
        p = sel(emit(Op::FGT, ay, ax), fsub(kf(kPi / 2), p), p);
        p = sel(emit(Op::FLT, x, kf(0)), fsub(kf(kPi), p), p);
        return copysign(p, y);
    }
    uint32_t atan1(uint32_t x) {
        uint32_t ax = emit(Op::FABS, x);
        uint32_t big = emit(Op::FGT, ax, kf(1));
        uint32_t t = sel(big, emit(Op::RCP, ax), ax);
        uint32_t p = atan_poly(t);
        p = sel(big, fsub(kf(kPi / 2), p), p);
        return copysign(p, x);
    }
    uint32_t exp_(uint32_t x) { return emit(Op::EXP2, fmul(x, kf(std::numbers::log2e_v<float>))); }
    uint32_t log_(uint32_t x) { return fmul(emit(Op::LOG2, x), kf(std::numbers::ln2_v<float>)); }

    uint32_t det2(uint32_t a, uint32_t b, uint32_t c, uint32_t d) {
        return fsub(fmul(a, d), fmul(b, c));
    }

    // Determinant of an n x n matrix given column-major scalars.
    uint32_t determinant(const std::vector<uint32_t>& mm, uint32_t n) {
        auto at = [&](uint32_t col, uint32_t row) { return mm[col * n + row]; };
        if (n == 2) return det2(at(0, 0), at(1, 0), at(0, 1), at(1, 1));
        if (n == 3) {
            uint32_t c0 = det2(at(1, 1), at(2, 1), at(1, 2), at(2, 2));
            uint32_t c1 = det2(at(0, 1), at(2, 1), at(0, 2), at(2, 2));
            uint32_t c2 = det2(at(0, 1), at(1, 1), at(0, 2), at(1, 2));
            return fadd(fsub(fmul(at(0, 0), c0), fmul(at(1, 0), c1)), fmul(at(2, 0), c2));
        }
        // 4x4: expansion along the first row with 3x3 minors.
        uint32_t acc = kNone;
        for (uint32_t c = 0; c < 4; ++c) {
            std::vector<uint32_t> minor;
            for (uint32_t cc = 0; cc < 4; ++cc) {
                if (cc == c) continue;
                for (uint32_t r = 1; r < 4; ++r) minor.push_back(at(cc, r));
            }
            uint32_t term = fmul(at(c, 0), determinant(minor, 3));
            acc = acc == kNone ? term : (c % 2 ? fsub(acc, term) : fadd(acc, term));
        }
        return acc;
    }

    std::vector<uint32_t> inverse(const std::vector<uint32_t>& mm, uint32_t n) {
        auto at = [&](uint32_t col, uint32_t row) { return mm[col * n + row]; };
        uint32_t inv_det = emit(Op::RCP, determinant(mm, n));
        std::vector<uint32_t> out(n * n);
        for (uint32_t col = 0; col < n; ++col) {
            for (uint32_t row = 0; row < n; ++row) {
                // inverse[col][row] = cofactor(row, col) / det (the adjugate is the transposed
                // cofactor matrix)
                std::vector<uint32_t> minor;
                for (uint32_t cc = 0; cc < n; ++cc) {
                    if (cc == row) continue;
                    for (uint32_t rr = 0; rr < n; ++rr)
                        if (rr != col) minor.push_back(at(cc, rr));
                }
                uint32_t cof = n == 2 ? minor[0] : determinant(minor, n - 1);
                if ((row + col) % 2) cof = emit(Op::FNEG, cof);
                out[col * n + row] = fmul(cof, inv_det);
            }
        }
        return out;
    }

    Val glsl(const Inst& in) {
        const uint32_t op = in.operand(3);
        auto a = [&](uint32_t i) -> const Val& { return value(in.operand(4 + i)); };
        auto each1 = [&](auto fn) {
            Val v;
            for (uint32_t r : a(0).r) v.r.push_back(fn(r));
            return v;
        };
        auto each2 = [&](auto fn) {
            const Val& x = a(0);
            const Val& y = a(1);
            Val v;
            for (size_t i = 0; i < x.r.size(); ++i)
                v.r.push_back(fn(x.r[i], y.r.size() == 1 ? y.r[0] : y.r.at(i)));
            return v;
        };
        auto each3 = [&](auto fn) {
            const Val& x = a(0);
            const Val& y = a(1);
            const Val& z = a(2);
            Val v;
            for (size_t i = 0; i < x.r.size(); ++i)
                v.r.push_back(fn(x.r[i], y.r.size() == 1 ? y.r[0] : y.r.at(i),
                                 z.r.size() == 1 ? z.r[0] : z.r.at(i)));
            return v;
        };
        switch (op) {
            case GLSLstd450Round:
            case GLSLstd450RoundEven:
                return cw1(Op::FRNDE, a(0));
            case GLSLstd450Trunc:
                return cw1(Op::FTRUNC, a(0));
            case GLSLstd450FAbs:
                return cw1(Op::FABS, a(0));
            case GLSLstd450SAbs:
                return cw1(Op::IABS, a(0));
            case GLSLstd450FSign:
                return cw1(Op::FSIGN, a(0));
            case GLSLstd450SSign:
                return cw1(Op::ISIGN, a(0));
            case GLSLstd450Floor:
                return cw1(Op::FFLOOR, a(0));
            case GLSLstd450Ceil:
                return cw1(Op::FCEIL, a(0));
            case GLSLstd450Fract:
                return cw1(Op::FFRACT, a(0));
            case GLSLstd450Radians:
                return each1([&](uint32_t x) { return fmul(x, kf(kPi / 180.0f)); });
            case GLSLstd450Degrees:
                return each1([&](uint32_t x) { return fmul(x, kf(180.0f / kPi)); });
            case GLSLstd450Sin:
                return cw1(Op::SIN, a(0));
            case GLSLstd450Cos:
                return cw1(Op::COS, a(0));
            case GLSLstd450Tan:
                return each1([&](uint32_t x) {
                    return fmul(emit(Op::SIN, x), emit(Op::RCP, emit(Op::COS, x)));
                });
            case GLSLstd450Asin:
                return each1(
                    [&](uint32_t x) { return atan2(x, emit(Op::SQRT, fsub(kf(1), fmul(x, x)))); });
            case GLSLstd450Acos:
                return each1(
                    [&](uint32_t x) { return atan2(emit(Op::SQRT, fsub(kf(1), fmul(x, x))), x); });
            case GLSLstd450Atan:
                return each1([&](uint32_t x) { return atan1(x); });
            case GLSLstd450Atan2:
                return each2([&](uint32_t y, uint32_t x) { return atan2(y, x); });
            case GLSLstd450Sinh:
            case GLSLstd450Cosh:
                return each1([&](uint32_t x) {
                    uint32_t e = exp_(x), ei = emit(Op::RCP, e);
                    return fmul(op == GLSLstd450Sinh ? fsub(e, ei) : fadd(e, ei), kf(0.5f));
                });
            case GLSLstd450Tanh:
                return each1([&](uint32_t x) {
                    uint32_t c = emit(Op::FMIN, emit(Op::FMAX, x, kf(-10.0f)), kf(10.0f));
                    uint32_t e = exp_(fmul(c, kf(2.0f)));
                    return fmul(fsub(e, kf(1)), emit(Op::RCP, fadd(e, kf(1))));
                });
            case GLSLstd450Asinh:
                return each1([&](uint32_t x) {
                    uint32_t ax = emit(Op::FABS, x);
                    uint32_t r = log_(fadd(ax, emit(Op::SQRT, fmad(x, x, kf(1)))));
                    return copysign(r, x);
                });
            case GLSLstd450Acosh:
                return each1(
                    [&](uint32_t x) { return log_(fadd(x, emit(Op::SQRT, fmad(x, x, kf(-1))))); });
            case GLSLstd450Atanh:
                return each1([&](uint32_t x) {
                    return fmul(log_(fmul(fadd(kf(1), x), emit(Op::RCP, fsub(kf(1), x)))),
                                kf(0.5f));
                });
            case GLSLstd450Pow:
                return each2([&](uint32_t x, uint32_t y) {
                    return emit(Op::EXP2, fmul(y, emit(Op::LOG2, x)));
                });
            case GLSLstd450Exp:
                return each1([&](uint32_t x) { return exp_(x); });
            case GLSLstd450Log:
                return each1([&](uint32_t x) { return log_(x); });
            case GLSLstd450Exp2:
                return cw1(Op::EXP2, a(0));
            case GLSLstd450Log2:
                return cw1(Op::LOG2, a(0));
            case GLSLstd450Sqrt:
                return cw1(Op::SQRT, a(0));
            case GLSLstd450InverseSqrt:
                return cw1(Op::RSQ, a(0));
            case GLSLstd450Determinant: {
                const uint32_t n = m.type(m.result_type(in.operand(4))).count;
                return Val{{determinant(a(0).r, n)}};
            }
            case GLSLstd450MatrixInverse: {
                const uint32_t n = m.type(in.operand(0)).count;
                return Val{inverse(a(0).r, n)};
            }
            case GLSLstd450Modf:
            case GLSLstd450ModfStruct: {
                Val frac, whole;
                for (uint32_t x : a(0).r) {
                    uint32_t w = emit(Op::FTRUNC, x);
                    whole.r.push_back(w);
                    frac.r.push_back(fsub(x, w));
                }
                if (op == GLSLstd450Modf) {
                    store(pointer(in.operand(5)), whole);
                    return frac;
                }
                frac.r.insert(frac.r.end(), whole.r.begin(), whole.r.end());
                return frac;
            }
            case GLSLstd450FMin:
            case GLSLstd450NMin:
                return cw2(Op::FMIN, a(0), a(1));
            case GLSLstd450UMin:
                return cw2(Op::UMIN, a(0), a(1));
            case GLSLstd450SMin:
                return cw2(Op::IMIN, a(0), a(1));
            case GLSLstd450FMax:
            case GLSLstd450NMax:
                return cw2(Op::FMAX, a(0), a(1));
            case GLSLstd450UMax:
                return cw2(Op::UMAX, a(0), a(1));
            case GLSLstd450SMax:
                return cw2(Op::IMAX, a(0), a(1));
            case GLSLstd450FClamp:
            case GLSLstd450NClamp:
                return each3([&](uint32_t x, uint32_t lo, uint32_t hi) {
                    return emit(Op::FMIN, emit(Op::FMAX, x, lo), hi);
                });
            case GLSLstd450UClamp:
                return each3([&](uint32_t x, uint32_t lo, uint32_t hi) {
                    return emit(Op::UMIN, emit(Op::UMAX, x, lo), hi);
                });
            case GLSLstd450SClamp:
                return each3([&](uint32_t x, uint32_t lo, uint32_t hi) {
                    return emit(Op::IMIN, emit(Op::IMAX, x, lo), hi);
                });
            case GLSLstd450FMix:
                return each3(
                    [&](uint32_t x, uint32_t y, uint32_t t) { return fmad(t, fsub(y, x), x); });
            case GLSLstd450IMix:
                return each3([&](uint32_t x, uint32_t y, uint32_t t) { return sel(t, y, x); });
            case GLSLstd450Step: {
                // step(edge, x): 0.0 where x < edge, else 1.0.
                const Val& e = a(0);
                const Val& x = a(1);
                Val v;
                for (size_t i = 0; i < x.r.size(); ++i)
                    v.r.push_back(emit(Op::AND,
                                       emit(Op::FGE, x.r[i], e.r.size() == 1 ? e.r[0] : e.r.at(i)),
                                       kf(1.0f)));
                return v;
            }
            case GLSLstd450SmoothStep: {
                const Val& e0 = a(0);
                const Val& e1 = a(1);
                const Val& x = a(2);
                Val v;
                for (size_t i = 0; i < x.r.size(); ++i) {
                    uint32_t lo = e0.r.size() == 1 ? e0.r[0] : e0.r.at(i);
                    uint32_t hi = e1.r.size() == 1 ? e1.r[0] : e1.r.at(i);
                    uint32_t t =
                        emit(Op::FSAT, fmul(fsub(x.r[i], lo), emit(Op::RCP, fsub(hi, lo))));
                    v.r.push_back(fmul(fmul(t, t), fmad(t, kf(-2.0f), kf(3.0f))));
                }
                return v;
            }
            case GLSLstd450Fma:
                return cw3(Op::FFMA, a(0), a(1), a(2));
            case GLSLstd450Ldexp:
                return each2([&](uint32_t x, uint32_t e) {
                    return fmul(x, emit(Op::EXP2, emit(Op::I2F, e)));
                });
            case GLSLstd450Length: {
                const Val& x = a(0);
                if (x.r.size() == 1) return Val{{emit(Op::FABS, x.r[0])}};
                return Val{{emit(Op::SQRT, dot(x.r, x.r))}};
            }
            case GLSLstd450Distance: {
                Val d = cw2(Op::FSUB, a(0), a(1));
                if (d.r.size() == 1) return Val{{emit(Op::FABS, d.r[0])}};
                return Val{{emit(Op::SQRT, dot(d.r, d.r))}};
            }
            case GLSLstd450Cross: {
                const Val& x = a(0);
                const Val& y = a(1);
                Val v;
                v.r.push_back(fsub(fmul(x.r[1], y.r[2]), fmul(x.r[2], y.r[1])));
                v.r.push_back(fsub(fmul(x.r[2], y.r[0]), fmul(x.r[0], y.r[2])));
                v.r.push_back(fsub(fmul(x.r[0], y.r[1]), fmul(x.r[1], y.r[0])));
                return v;
            }
            case GLSLstd450Normalize: {
                const Val& x = a(0);
                uint32_t inv = emit(Op::RSQ, dot(x.r, x.r));
                Val v;
                for (uint32_t r : x.r) v.r.push_back(fmul(r, inv));
                return v;
            }
            case GLSLstd450FaceForward: {
                const Val& n = a(0);
                uint32_t d = dot(a(2).r, a(1).r);
                uint32_t c = emit(Op::FLT, d, kf(0));
                Val v;
                for (uint32_t r : n.r) v.r.push_back(sel(c, r, emit(Op::FNEG, r)));
                return v;
            }
            case GLSLstd450Reflect: {
                const Val& i = a(0);
                const Val& n = a(1);
                uint32_t f = fmul(dot(n.r, i.r), kf(-2.0f));
                Val v;
                for (size_t c = 0; c < i.r.size(); ++c) v.r.push_back(fmad(f, n.r[c], i.r[c]));
                return v;
            }
            case GLSLstd450Refract: {
                const Val& i = a(0);
                const Val& n = a(1);
                uint32_t eta = scalar(in.operand(6));
                uint32_t d = dot(n.r, i.r);
                // k = 1 - eta^2 * (1 - d^2)
                uint32_t kk = fsub(kf(1), fmul(fmul(eta, eta), fsub(kf(1), fmul(d, d))));
                uint32_t neg = emit(Op::FLT, kk, kf(0));
                uint32_t f = fmad(eta, d, emit(Op::SQRT, emit(Op::FMAX, kk, kf(0))));
                Val v;
                for (size_t c = 0; c < i.r.size(); ++c)
                    v.r.push_back(sel(neg, kf(0), fsub(fmul(eta, i.r[c]), fmul(f, n.r[c]))));
                return v;
            }
            default:
                break;
        }
        unsupported(fmt::format("GLSL.std.450 instruction {}", op));
    }

    // ---- register allocation and assembly ----------------------------------

    void assemble();
};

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

}  // namespace

isa::Program lower_to_isa(const std::vector<uint32_t>& spirv, Stage stage,
                          const ProgramInterface& iface, const std::string& name,
                          const LowerOptions& options) {
    spirv::Module m(spirv, name);
    return Lowering(m, stage, iface, name, options).run();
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
