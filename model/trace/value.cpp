#include "trace/value.hpp"

#include <fmt/format.h>

#include <cstring>

#include "common/error.hpp"

namespace gpusim::trace {

const std::string* EnumSig::name_of(int64_t v) const {
    for (const auto& [name, value] : values) {
        if (value == v) return &name;
    }
    return nullptr;
}

Value Value::boolean(bool b) {
    Value v;
    v.kind_ = Kind::Bool;
    v.b_ = b;
    v.i_ = b;
    v.u_ = b;
    return v;
}

Value Value::sint(int64_t x) {
    Value v;
    v.kind_ = Kind::SInt;
    v.i_ = x;
    v.u_ = static_cast<uint64_t>(x);
    return v;
}

Value Value::uint(uint64_t x) {
    Value v;
    v.kind_ = Kind::UInt;
    v.u_ = x;
    v.i_ = static_cast<int64_t>(x);
    return v;
}

Value Value::f32(float x) {
    Value v;
    v.kind_ = Kind::Float;
    v.f_ = x;
    v.d_ = x;
    return v;
}

Value Value::f64(double x) {
    Value v;
    v.kind_ = Kind::Double;
    v.d_ = x;
    v.f_ = static_cast<float>(x);
    return v;
}

Value Value::string(std::string s) {
    Value v;
    v.kind_ = Kind::String;
    v.str_ = std::move(s);
    return v;
}

Value Value::blob(std::string bytes) {
    Value v;
    v.kind_ = Kind::Blob;
    v.str_ = std::move(bytes);
    return v;
}

Value Value::enumeration(const EnumSig* sig, int64_t x) {
    Value v;
    v.kind_ = Kind::Enum;
    v.enum_sig_ = sig;
    v.i_ = x;
    v.u_ = static_cast<uint64_t>(x);
    return v;
}

Value Value::bitmask(const BitmaskSig* sig, uint64_t x) {
    Value v;
    v.kind_ = Kind::Bitmask;
    v.bitmask_sig_ = sig;
    v.u_ = x;
    v.i_ = static_cast<int64_t>(x);
    return v;
}

Value Value::array(std::vector<Value> elems) {
    Value v;
    v.kind_ = Kind::Array;
    v.elems_ = std::move(elems);
    return v;
}

Value Value::structure(const StructSig* sig, std::vector<Value> members) {
    Value v;
    v.kind_ = Kind::Struct;
    v.struct_sig_ = sig;
    v.elems_ = std::move(members);
    return v;
}

Value Value::pointer(uint64_t address) {
    Value v;
    v.kind_ = Kind::Pointer;
    v.u_ = address;
    v.i_ = static_cast<int64_t>(address);
    return v;
}

Value Value::repr(Value human, Value machine) {
    Value v;
    v.kind_ = Kind::Repr;
    v.elems_.push_back(std::move(human));
    v.elems_.push_back(std::move(machine));
    return v;
}

Value Value::wstring(std::u32string s) {
    Value v;
    v.kind_ = Kind::WString;
    v.wstr_ = std::move(s);
    return v;
}

static const char* kind_name(Value::Kind k) {
    switch (k) {
        case Value::Kind::Null:
            return "null";
        case Value::Kind::Bool:
            return "bool";
        case Value::Kind::SInt:
            return "signed integer";
        case Value::Kind::UInt:
            return "unsigned integer";
        case Value::Kind::Float:
            return "float";
        case Value::Kind::Double:
            return "double";
        case Value::Kind::String:
            return "string";
        case Value::Kind::Blob:
            return "blob";
        case Value::Kind::Enum:
            return "enum";
        case Value::Kind::Bitmask:
            return "bitmask";
        case Value::Kind::Array:
            return "array";
        case Value::Kind::Struct:
            return "struct";
        case Value::Kind::Pointer:
            return "pointer";
        case Value::Kind::Repr:
            return "repr";
        case Value::Kind::WString:
            return "wide string";
    }
    return "?";
}

int64_t Value::to_int(std::string_view what) const {
    switch (kind_) {
        case Kind::Null:
            return 0;
        case Kind::Bool:
        case Kind::SInt:
        case Kind::UInt:
        case Kind::Enum:
        case Kind::Bitmask:
        case Kind::Pointer:
            return i_;
        case Kind::Float:
        case Kind::Double:
            return static_cast<int64_t>(d_);
        case Kind::Repr:
            return machine().to_int(what);
        default:
            break;
    }
    fail("{}: expected an integer, got a {}", what, kind_name(kind_));
}

uint64_t Value::to_uint(std::string_view what) const {
    return static_cast<uint64_t>(to_int(what));
}

double Value::to_double(std::string_view what) const {
    switch (kind_) {
        case Kind::Float:
        case Kind::Double:
            return d_;
        case Kind::SInt:
        case Kind::Enum:
            return static_cast<double>(i_);
        case Kind::Null:
        case Kind::Bool:
        case Kind::UInt:
        case Kind::Bitmask:
        case Kind::Pointer:
            return static_cast<double>(u_);
        case Kind::Repr:
            return machine().to_double(what);
        default:
            break;
    }
    fail("{}: expected a number, got a {}", what, kind_name(kind_));
}

bool Value::operator==(const Value& o) const {
    if (kind_ != o.kind_) return false;
    switch (kind_) {
        case Kind::Null:
            return true;
        case Kind::Bool:
            return b_ == o.b_;
        case Kind::SInt:
            return i_ == o.i_;
        case Kind::UInt:
        case Kind::Pointer:
            return u_ == o.u_;
        case Kind::Float:
            return std::memcmp(&f_, &o.f_, sizeof f_) == 0;
        case Kind::Double:
            return std::memcmp(&d_, &o.d_, sizeof d_) == 0;
        case Kind::String:
        case Kind::Blob:
            return str_ == o.str_;
        case Kind::WString:
            return wstr_ == o.wstr_;
        case Kind::Enum:
            return i_ == o.i_ &&
                   (enum_sig_ == o.enum_sig_ ||
                    (enum_sig_ && o.enum_sig_ && enum_sig_->values == o.enum_sig_->values));
        case Kind::Bitmask:
            return u_ == o.u_ && (bitmask_sig_ == o.bitmask_sig_ ||
                                  (bitmask_sig_ && o.bitmask_sig_ &&
                                   bitmask_sig_->flags == o.bitmask_sig_->flags));
        case Kind::Struct:
            if (!(struct_sig_ == o.struct_sig_ ||
                  (struct_sig_ && o.struct_sig_ && struct_sig_->name == o.struct_sig_->name &&
                   struct_sig_->member_names == o.struct_sig_->member_names)))
                return false;
            return elems_ == o.elems_;
        case Kind::Array:
        case Kind::Repr:
            return elems_ == o.elems_;
    }
    return false;
}

std::string Value::to_string(size_t max_elems) const {
    switch (kind_) {
        case Kind::Null:
            return "NULL";
        case Kind::Bool:
            return b_ ? "true" : "false";
        case Kind::SInt:
            return fmt::format("{}", i_);
        case Kind::UInt:
            return fmt::format("{}", u_);
        case Kind::Float:
            return fmt::format("{}", f_);
        case Kind::Double:
            return fmt::format("{}", d_);
        case Kind::String: {
            std::string s = str_.size() > 64 ? str_.substr(0, 61) + "..." : str_;
            for (auto& c : s)
                if (c == '\n') c = ' ';
            return fmt::format("\"{}\"", s);
        }
        case Kind::Blob:
            return fmt::format("blob({})", str_.size());
        case Kind::WString:
            return fmt::format("L\"({} chars)\"", wstr_.size());
        case Kind::Enum: {
            if (enum_sig_) {
                if (const std::string* n = enum_sig_->name_of(i_)) return *n;
            }
            return fmt::format("{}", i_);
        }
        case Kind::Bitmask: {
            if (!bitmask_sig_) return fmt::format("0x{:x}", u_);
            std::string out;
            uint64_t left = u_;
            for (const auto& [name, flag] : bitmask_sig_->flags) {
                if ((flag == 0 && u_ == 0) || (flag != 0 && (left & flag) == flag)) {
                    if (!out.empty()) out += " | ";
                    out += name;
                    left &= ~flag;
                    if (flag == 0) break;
                }
            }
            if (left) {
                if (!out.empty()) out += " | ";
                out += fmt::format("0x{:x}", left);
            }
            return out.empty() ? "0" : out;
        }
        case Kind::Pointer:
            return fmt::format("0x{:x}", u_);
        case Kind::Repr:
            return human().to_string(max_elems);
        case Kind::Array:
        case Kind::Struct: {
            std::string out = "{";
            for (size_t i = 0; i < elems_.size(); ++i) {
                if (i) out += ", ";
                if (i >= max_elems) {
                    out += fmt::format("... ({} in all)", elems_.size());
                    break;
                }
                if (kind_ == Kind::Struct && struct_sig_ && i < struct_sig_->member_names.size())
                    out += struct_sig_->member_names[i] + " = ";
                out += elems_[i].to_string(max_elems);
            }
            return out + "}";
        }
    }
    return "?";
}

const std::string& Call::name() const {
    static const std::string unknown = "<unknown>";
    return sig ? sig->name : unknown;
}

const Value& Call::arg(size_t index) const {
    if (index >= args.size()) {
        std::string arg_name = sig && index < sig->arg_names.size() ? sig->arg_names[index]
                                                                    : fmt::format("#{}", index);
        fail("call {} {}: argument '{}' is missing from the trace", no, name(), arg_name);
    }
    return args[index];
}

std::string Call::to_string(size_t max_elems) const {
    std::string out = fmt::format("{} {}(", no, name());
    for (size_t i = 0; i < args.size(); ++i) {
        if (i) out += ", ";
        if (sig && i < sig->arg_names.size()) out += sig->arg_names[i] + " = ";
        out += args[i].to_string(max_elems);
    }
    out += ")";
    if (has_ret) out += " = " + ret.to_string(max_elems);
    return out;
}

bool same_call(const Call& a, const Call& b) {
    if (a.no != b.no || a.thread != b.thread || a.name() != b.name() || a.has_ret != b.has_ret ||
        a.flags != b.flags)
        return false;
    if (a.sig && b.sig && a.sig->arg_names != b.sig->arg_names) return false;
    if (a.args != b.args) return false;
    return !a.has_ret || a.ret == b.ret;
}

}  // namespace gpusim::trace
