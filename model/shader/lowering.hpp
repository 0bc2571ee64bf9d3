#pragma once

// The lowering's internals (lower.hpp is its interface): one Lowering per
// shader stage walks a SPIR-V module and emits virtual-register ISA code,
// which register allocation (regalloc.hpp) and assembly turn into an
// isa::Program. Its parts, each in its file:
//   lower.cpp          emission, values, the walk and assembly
//   regalloc.cpp       live intervals and linear scan
//   lower_io.cpp       variables: inputs, outputs, uniforms, patch memory
//   lower_memory.cpp   pointers, access chains, loads and stores
//   lower_control.cpp  structured control flow, phis
//   lower_alu.cpp      the instructions (a table for the one-to-one ones)
//   lower_texture.cpp  texture lookups and queries
//   lower_glsl450.cpp  the GLSL.std.450 extended instructions

#include <glslang/SPIRV/GLSL.std.450.h>

#include <bit>
#include <map>
#include <numbers>
#include <optional>
#include <string>
#include <tuple>
#include <unordered_map>
#include <unordered_set>
#include <vector>

#include "common/error.hpp"
#include "shader/lower.hpp"
#include "shader/regalloc.hpp"
#include "shader/spirv_module.hpp"

namespace gpusim::shader::lowering {

using isa::Op;
using spirv::Inst;
using spirv::Module;

constexpr uint32_t kConst = 0x80000000u;  // operand refers to constant bank entry
constexpr uint32_t kNone = 0xffffffffu;
constexpr uint32_t kStop = 0xfffffffeu;

inline bool is_const(uint32_t r) {
    return r != kNone && (r & kConst);
}

struct VTex {
    isa::TexOperands op;
    std::array<uint32_t, 4> dst{};
    std::vector<uint32_t> coord, extra;
    uint32_t slot_index = 0xffffffffu;  // a sampler array's run-time index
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
    // A uniform block's row-major matrix (GL 4.6 §7.6.2.2: its rows
    // matrix_stride apart), and the bytes between the components of the
    // vector pointed at (a row-major matrix's column: matrix_stride).
    bool row_major = false;
    uint32_t vector_stride = 4;
    std::vector<std::pair<uint32_t, uint32_t>> dyn;  // (index register, stride)
    bool packed = false;  // patch memory: inside gl_ClipDistance, one dword an element
    // An array of uniform blocks: the element chosen, a constant or (block_reg)
    // a register, added to the variable's first block.
    uint32_t block_elem = 0, block_reg = 0xffffffffu;
};

struct SamplerRef {
    uint32_t slot = 0;
    uint32_t image_type = 0;  // OpTypeImage
    // An element of a sampler array chosen at run time: the index register
    // and the array's length (slot is the first element's).
    uint32_t index = 0xffffffffu;
    uint32_t count = 1;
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
    // InputInterp of a struct or block: the slot and interpolation of each
    // scalar (empty for a plain input: location, component and interp say).
    std::vector<uint32_t> slots;
    std::vector<uint8_t> interps;
    // PatchIn / PatchOut (tessellation stages): `base` is a dword of patch
    // memory; a per-vertex variable's outer array index is the vertex; the
    // tessellation levels are packed one dword per element.
    bool per_vertex = false, packed = false;
};

// Where a fragment input load interpolates: IPA (its own qualifier), or for
// interpolateAtCentroid, -Sample and -Offset the centroid, IPAS at sample a
// or IPAO at offset (a, b).
struct IpaAt {
    isa::Op op = isa::Op::IPA;
    uint8_t flags = 0;
    uint32_t a = ~0u, b = ~0u;
};

struct LoopCtx {
    uint32_t header, merge, cont;
    bool has_cont = false;  // a CONT was emitted: the continue block starts with CONTJOIN
};

class Lowering {
  public:
    // ---- core ----
    Lowering(const Module& mod, Stage st, const ProgramInterface& ifc, std::string nm,
             const LowerOptions& o)
        : m(mod), stage(st), iface(ifc), name(std::move(nm)), opt(o) {}
    isa::Program run();

  private:
    const Module& m;
    Stage stage;
    IpaAt ipa_at;  // set while lowering an interpolateAt* call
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

    // ---- errors ----
    [[noreturn]] void unsupported(const std::string& what) {
        fail("{}: {} is not supported by the shader compiler", name, what);
    }

    // ---- registers and emission ----
    uint32_t vreg(bool mut = false);
    uint32_t k(uint32_t bits);
    uint32_t kf(float f) { return k(std::bit_cast<uint32_t>(f)); }
    uint32_t ktrue() { return k(0xffffffffu); }
    uint32_t emit(Op op, uint32_t a = kNone, uint32_t b = kNone, uint32_t c = kNone,
                  uint8_t flags = 0);
    void emit_to(uint32_t dst, Op op, uint32_t a, uint32_t b = kNone, uint32_t c = kNone);
    void mov(uint32_t dst, uint32_t src) { emit_to(dst, Op::MOV, src); }
    void control(Op op, uint32_t a = kNone);
    uint32_t fmul(uint32_t a, uint32_t b) { return emit(Op::FMUL, a, b); }
    uint32_t fadd(uint32_t a, uint32_t b) { return emit(Op::FADD, a, b); }
    uint32_t fsub(uint32_t a, uint32_t b) { return emit(Op::FSUB, a, b); }
    uint32_t fmad(uint32_t a, uint32_t b, uint32_t c) { return emit(Op::FMAD, a, b, c); }
    uint32_t sel(uint32_t c, uint32_t a, uint32_t b) { return emit(Op::SEL, c, a, b); }

    // ---- values ----
    uint32_t ncomp(uint32_t type) { return m.scalar_count(type); }
    const Val& value(uint32_t id);
    uint32_t scalar(uint32_t id);
    // The sampler slots a type takes: 1 for a sampler, its elements' or
    // members' for an array or struct of samplers only; 0 for anything else.
    uint32_t sampler_slots(uint32_t type) const;
    void set(uint32_t id, Val v) { vals[id] = std::move(v); }
    uint32_t lit(const Inst& in, uint32_t i) { return in.operand(i); }
    // Constant integer value of an id (for indices), or nullopt.
    std::optional<uint32_t> const_int(uint32_t id);

    // ---- variables ----
    void scan_dynamic_indexing();
    uint32_t per_location_components(uint32_t type);
    // The leaves of an input or output of `type` at `location`: each run of
    // locations of one vector, matrix or array of them, with the first of
    // its scalars in the variable (GLSL 4.60 §4.4.1: a struct's or block's
    // members take consecutive locations, a member's own Location aside).
    struct IoLeaf {
        uint32_t location, components, locations, first;
        uint8_t interp;
        bool integer;
    };
    void io_leaves(uint32_t type, uint32_t location, uint32_t first, uint8_t interp,
                   std::vector<IoLeaf>& out);
    std::vector<uint32_t> member_locations(uint32_t struct_type, uint32_t first_location);
    static uint8_t interp_of(const spirv::Decorations& d);
    bool has_builtin_member(uint32_t type);
    static isa::Builtin builtin_of(spv::BuiltIn b);
    std::vector<uint32_t> fresh(uint32_t n, bool mut);
    void declare_variables();
    void declare_loose_uniform(const spirv::Variable& v, Var& var, bool sampler);
    std::optional<uint32_t> named_location(const std::map<std::string, uint32_t>* table,
                                           const std::string& n);
    bool tessellation() const { return stage == Stage::TessControl || stage == Stage::TessEval; }
    // The stages whose inputs are read from patch memory: the tessellation
    // stages, and geometry (its input primitive's vertices).
    bool patch_inputs() const { return tessellation() || stage == Stage::Geometry; }
    // Where a located tessellation input or output starts in patch memory.
    uint32_t patch_base(const spirv::Variable& v, const spirv::Decorations& d);
    // Tessellation inputs and outputs live in patch memory, not registers.
    void declare_patch_var(const spirv::Variable& v, Var& var, const spirv::Decorations& d,
                           bool output);
    void declare_input(const spirv::Variable& v, Var& var, const spirv::Decorations& d_in,
                       uint32_t n);
    void declare_output(const spirv::Variable& v, Var& var, const spirv::Decorations& d_in,
                        uint32_t n);
    // IoVars hold virtual registers until allocation.
    struct IoVarV : isa::IoVar {
        std::vector<uint32_t> regs_v;
    };
    std::vector<IoVarV> prog_inputs_v, prog_outputs_v;

    // ---- pointers ----
    Ptr pointer(uint32_t id);
    void access_chain(const Inst& in);
    std::unordered_map<uint32_t, SamplerRef> samplers_by_ptr;
    // Dwords between elements of an array in patch memory: one location per
    // element's location, or one dword for the packed tessellation levels.
    uint32_t patch_stride(uint32_t elem, const Var& var, bool packed = false) {
        return var.packed || packed ? ncomp(elem) : m.location_count(elem) * 4;
    }
    static uint32_t builtin_slot(spv::BuiltIn b);
    uint32_t member_slot(uint32_t struct_type, uint32_t member, const Var& var);
    void patch_chain(const Inst& in, Ptr& p, const Var& var);
    // The patch-memory dword of every scalar of a value of `type` at `base`
    // (UINT32_MAX for gl_PerVertex members that have no place there).
    void patch_offsets(uint32_t type, uint32_t base, const Var& var, bool vertex_level,
                       std::vector<uint32_t>& out, bool packed = false);
    // The dynamic part of a pointer as one register (0 when there is none).
    uint32_t dynamic_index(const Ptr& p);
    // The byte offsets of a uniform's scalars: a matrix's columns mstride
    // apart, or a row-major one's rows; `vstride` between a vector's
    // components (a row-major matrix's column vector: mstride).
    void uniform_offsets(uint32_t type, uint32_t base, uint32_t mstride, bool row_major,
                         uint32_t vstride, std::vector<uint32_t>& out);
    uint32_t loose_stride = 0;  // the array stride of the loose uniform being loaded
    Val load(const Ptr& p, uint32_t result_type);
    void store(const Ptr& p, const Val& v);
    void note_fragment_output(uint32_t var);
    std::tuple<uint32_t, uint32_t, uint32_t> selection(const Ptr& p, const Var& var);
    Val load_selected(const Ptr& p, const Var& var, uint32_t n);

    // ---- control flow ----
    void allocate_phis();
    // Moves for the phis of `to` along the edge from `from`, as one parallel copy.
    void phi_moves(uint32_t from, uint32_t to);
    enum class Edge { Normal, Break, Continue, Back };
    Edge classify(uint32_t target, uint32_t stop);
    // Takes the edge for the lanes where `cond` is true (ktrue(): all).
    // Returns whether the walk stops here.
    bool take_edge(uint32_t from, uint32_t target, uint32_t stop, uint32_t cond);
    void walk(uint32_t label, uint32_t stop);
    // Emits the branch at the end of `b`; returns the next block to walk in
    // this region, or kStop.
    uint32_t terminate(const spirv::Block& b, uint32_t stop);
    void arm(uint32_t from, uint32_t target, uint32_t stop);
    uint32_t emit_loop(const spirv::Block& h);

    // ---- instructions ----
    Val cw1(Op op, const Val& a);
    Val cw2(Op op, const Val& a, const Val& b);
    Val cw2_swapped(Op op, const Val& a, const Val& b) { return cw2(op, b, a); }
    Val cw3(Op op, const Val& a, const Val& b, const Val& c);
    Val nots(const Val& a) { return cw1(Op::NOT, a); }
    uint32_t dot(const std::vector<uint32_t>& a, const std::vector<uint32_t>& b);
    // Column c of a matrix value with `rows` rows.
    static std::vector<uint32_t> column(const Val& mat, uint32_t c, uint32_t rows) {
        return std::vector<uint32_t>(mat.r.begin() + c * rows, mat.r.begin() + (c + 1) * rows);
    }
    // Scalar offset of a composite member path (OpCompositeExtract/Insert).
    std::pair<uint32_t, uint32_t> composite_path(uint32_t type, const Inst& in, uint32_t first);
    void body(const spirv::Block& b);
    void instruction(const Inst& in);
    SamplerRef sampler_of(uint32_t id);
    Val texture(const Inst& in);
    Val texture_size(const Inst& in);
    void note_sampler(const SamplerRef& s, const isa::TexOperands& op);

    // ---- GLSL.std.450 ----
    static constexpr float kPi = std::numbers::pi_v<float>;
    // atan of t in [0, 1]: an odd polynomial, maximum error about 1e-5 radians.
    uint32_t atan_poly(uint32_t t);
    // The magnitude of a with the sign of s.
    uint32_t copysign(uint32_t a, uint32_t s) {
        return emit(Op::OR, emit(Op::AND, a, k(0x7fffffffu)), emit(Op::AND, s, k(0x80000000u)));
    }
    uint32_t atan2(uint32_t y, uint32_t x);
    uint32_t atan1(uint32_t x);
    uint32_t exp_(uint32_t x) { return emit(Op::EXP2, fmul(x, kf(std::numbers::log2e_v<float>))); }
    uint32_t log_(uint32_t x) { return fmul(emit(Op::LOG2, x), kf(std::numbers::ln2_v<float>)); }
    uint32_t det2(uint32_t a, uint32_t b, uint32_t c, uint32_t d) {
        return fsub(fmul(a, d), fmul(b, c));
    }
    // Determinant of an n x n matrix given column-major scalars.
    uint32_t determinant(const std::vector<uint32_t>& mm, uint32_t n);
    std::vector<uint32_t> inverse(const std::vector<uint32_t>& mm, uint32_t n);
    Val glsl(const Inst& in);

    // ---- register allocation and assembly ----
    void assemble();
    regalloc::Assignment allocate() const;
    void resolve_control();
};

}  // namespace gpusim::shader::lowering
