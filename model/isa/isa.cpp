#include "isa/isa.hpp"

#include <fmt/format.h>

#include <bit>

namespace gpusim::isa {

const char* class_name(OpClass c) {
    switch (c) {
        case OpClass::Alu:
            return "alu";
        case OpClass::Sfu:
            return "sfu";
        case OpClass::Texture:
            return "texture";
        case OpClass::Interp:
            return "interp";
        case OpClass::Branch:
            return "branch";
        case OpClass::Memory:
            return "memory";
        case OpClass::Count:
            break;
    }
    return "?";
}

const OpInfo& op_info(Op op) {
    static const OpInfo table[] = {
#define GPUSIM_ISA_INFO(name, cls, nsrc, desc) {#name, OpClass::cls, nsrc, desc},
        GPUSIM_ISA_OPS(GPUSIM_ISA_INFO)
#undef GPUSIM_ISA_INFO
    };
    static const OpInfo bad{"?", OpClass::Alu, 0, "?"};
    auto i = static_cast<size_t>(op);
    return i < static_cast<size_t>(Op::Count) ? table[i] : bad;
}

InstrMix Program::static_mix() const {
    InstrMix m;
    for (const auto& in : code)
        if (in.op != Op::END) ++m.by_class[static_cast<size_t>(op_class(in.op))];
    return m;
}

const IoVar* Program::output(Builtin b) const {
    for (const auto& o : outputs)
        if (o.builtin == b) return &o;
    return nullptr;
}

const IoVar* Program::input(Builtin b) const {
    for (const auto& o : inputs)
        if (o.builtin == b) return &o;
    return nullptr;
}

namespace {

std::string reg(const Program& p, uint16_t r) {
    if (r < p.consts.size()) {
        uint32_t bits = p.consts[r];
        float f = std::bit_cast<float>(bits);
        // Show the constant the way it is most likely meant.
        if (bits == 0xffffffffu) return "~0";
        if (std::isfinite(f) && (f == 0 || (std::fabs(f) > 1e-6f && std::fabs(f) < 1e9f)))
            return fmt::format("{}", f);
        return fmt::format("0x{:x}", bits);
    }
    return fmt::format("r{}", r - p.consts.size());
}

const char* dim_name(TexOperands::Dim d) {
    switch (d) {
        case TexOperands::D2:
            return "2d";
        case TexOperands::Cube:
            return "cube";
        case TexOperands::D3:
            return "3d";
        case TexOperands::D2Array:
            return "2darray";
        case TexOperands::CubeArray:
            return "cubearray";
    }
    return "?";
}

const char* lod_name(TexOperands::Lod l) {
    switch (l) {
        case TexOperands::Implicit:
            return "";
        case TexOperands::Bias:
            return ".bias";
        case TexOperands::Explicit:
            return ".lod";
        case TexOperands::Grad:
            return ".grad";
        case TexOperands::Fetch:
            return ".fetch";
    }
    return "?";
}

}  // namespace

std::string disassemble(const Program& p, const Instr& in) {
    const OpInfo& info = op_info(in.op);
    std::string s = info.name;
    switch (in.op) {
        case Op::IF:
        case Op::BREAK:
        case Op::CONT:
        case Op::KILL:
            return fmt::format("{} {}", s, reg(p, in.src[0]));
        case Op::ELSE:
        case Op::ENDIF:
        case Op::CONTJOIN:
        case Op::LOOP:
        case Op::ENDLOOP:
        case Op::END:
            return s;
        case Op::EMIT:
        case Op::CUT:
            return fmt::format("{} stream {}", s, in.imm);
        case Op::IPAO:
        case Op::IPAS:
            return fmt::format("{}{} {}, in[{}].{}, {}{}", in.op == Op::IPAO ? "IPAO" : "IPAS",
                               in.flags & kInterpLinear ? ".linear" : "", reg(p, in.dst),
                               in.imm / 4, "xyzw"[in.imm % 4], reg(p, in.src[0]),
                               in.op == Op::IPAO ? ", " + reg(p, in.src[1]) : "");
        case Op::IPA:
            return fmt::format("IPA{}{} {}, in[{}].{}",
                               in.flags & kInterpFlat     ? ".flat"
                               : in.flags & kInterpLinear ? ".linear"
                                                          : "",
                               in.flags & kInterpCentroid ? ".centroid" : "", reg(p, in.dst),
                               in.imm / 4, "xyzw"[in.imm % 4]);
        case Op::LDU: {
            const uint32_t block = uint32_t(in.flags >> 1) & 15u;
            const std::string u =
                (block ? fmt::format("ub{}", block - 1) : std::string("u")) +
                (in.flags & kLduBlockIndexed ? fmt::format("[+{}]", reg(p, in.src[1])) : "");
            if (in.flags & kLduIndexed)
                return fmt::format("LDU {}, {}[{} + {}]", reg(p, in.dst), u, in.imm,
                                   reg(p, in.src[0]));
            return fmt::format("LDU {}, {}[{}]", reg(p, in.dst), u, in.imm);
        }
        case Op::LDPI:
            return fmt::format("LDPI {}, patch_in[{} + {}]", reg(p, in.dst), in.imm,
                               reg(p, in.src[0]));
        case Op::LDPO:
            return fmt::format("LDPO {}, patch_out[{} + {}]", reg(p, in.dst), in.imm,
                               reg(p, in.src[0]));
        case Op::STPO:
            return fmt::format("STPO patch_out[{} + {}], {}", in.imm, reg(p, in.src[0]),
                               reg(p, in.src[1]));
        case Op::LDR:
            return fmt::format("LDR {}, r{}[{}]", reg(p, in.dst), in.imm - p.consts.size(),
                               reg(p, in.src[0]));
        case Op::STR:
            return fmt::format("STR r{}[{}], {}", in.imm - p.consts.size(), reg(p, in.src[0]),
                               reg(p, in.src[1]));
        case Op::TEX: {
            const TexOperands& t = p.tex.at(in.imm);
            std::string s2 = fmt::format("TEX.{}{}{}{}{} {{", dim_name(t.dim), lod_name(t.lod),
                                         t.query == TexOperands::LodQuery ? ".lodq"
                                         : t.query == TexOperands::Gather ? ".gather"
                                                                          : "",
                                         t.proj ? ".proj" : "", t.shadow ? ".shadow" : "");
            for (int c = 0; c < 4; ++c) s2 += (c ? ", " : "") + reg(p, t.dst[size_t(c)]);
            s2 += fmt::format("}}, s{}{}, {{", t.slot,
                              t.slot_reg == TexOperands::kNoSlotReg
                                  ? ""
                                  : fmt::format("[+{} of {}]", reg(p, t.slot_reg), t.slots));
            for (int c = 0; c < t.num_coords; ++c)
                s2 += (c ? ", " : "") + reg(p, t.coord[size_t(c)]);
            s2 += "}";
            if (t.num_extra) {
                s2 += ", {";
                for (int c = 0; c < t.num_extra; ++c)
                    s2 += (c ? ", " : "") + reg(p, t.extra[size_t(c)]);
                s2 += "}";
            }
            if (t.offset[0] || t.offset[1] || t.offset[2])
                s2 += fmt::format(", offset ({}, {}, {})", t.offset[0], t.offset[1], t.offset[2]);
            return s2;
        }
        case Op::TXS: {
            const TexOperands& t = p.tex.at(in.imm);
            if (t.query == TexOperands::Levels)
                return fmt::format("TXS.levels {}, s{}", reg(p, t.dst[0]), t.slot);
            if (t.dst[2] != t.dst[0])
                return fmt::format("TXS {{{}, {}, {}}}, s{}, lod {}", reg(p, t.dst[0]),
                                   reg(p, t.dst[1]), reg(p, t.dst[2]), t.slot, reg(p, t.extra[0]));
            return fmt::format("TXS {{{}, {}}}, s{}, lod {}", reg(p, t.dst[0]), reg(p, t.dst[1]),
                               t.slot, reg(p, t.extra[0]));
        }
        case Op::DDX:
        case Op::DDY:
            return fmt::format("{}{} {}, {}", s, in.flags & kDerivFine ? ".fine" : "",
                               reg(p, in.dst), reg(p, in.src[0]));
        default:
            break;
    }
    s += " " + reg(p, in.dst);
    for (int k = 0; k < info.num_sources; ++k) s += ", " + reg(p, in.src[size_t(k)]);
    return s;
}

std::string disassemble(const Program& p) {
    std::string out;
    int depth = 0;
    for (size_t i = 0; i < p.code.size(); ++i) {
        const Instr& in = p.code[i];
        const bool opener =
            in.op == Op::IF || in.op == Op::LOOP || in.op == Op::ELSE || in.op == Op::CONTJOIN;
        if (in.op == Op::ENDIF || in.op == Op::ENDLOOP || in.op == Op::ELSE ||
            in.op == Op::CONTJOIN)
            --depth;
        out += fmt::format("{:5}: {:{}}{}\n", i, "", 2 * std::max(depth, 0), disassemble(p, in));
        if (opener) ++depth;
    }
    return out;
}

}  // namespace gpusim::isa
