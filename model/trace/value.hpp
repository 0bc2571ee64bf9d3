#pragma once

// The values and calls of an apitrace trace, as defined by apitrace's
// docs/FORMAT.markdown ("Values" and "Calls").

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace gpusim::trace {

// Type codes on the wire (FORMAT.markdown, "Values").
enum class Wire : uint8_t {
    Null = 0x00,
    False = 0x01,
    True = 0x02,
    SInt = 0x03,
    UInt = 0x04,
    Float = 0x05,
    Double = 0x06,
    String = 0x07,
    Blob = 0x08,
    Enum = 0x09,
    Bitmask = 0x0a,
    Array = 0x0b,
    Struct = 0x0c,
    Opaque = 0x0d,
    Repr = 0x0e,
    WString = 0x0f,
};

// Signatures are defined once in a trace and referenced by id afterwards.
struct FunctionSig {
    uint64_t id = 0;
    std::string name;
    std::vector<std::string> arg_names;
};

struct EnumSig {
    uint64_t id = 0;
    std::vector<std::pair<std::string, int64_t>> values;
    // The first name with this value, or nullptr.
    const std::string* name_of(int64_t v) const;
};

struct BitmaskSig {
    uint64_t id = 0;
    std::vector<std::pair<std::string, uint64_t>> flags;
};

struct StructSig {
    uint64_t id = 0;
    std::string name;
    std::vector<std::string> member_names;
};

struct StackFrame {
    uint64_t id = 0;
    std::string module, function, filename;
    uint64_t line = 0, offset = 0;
    bool has_line = false, has_offset = false;
};

class Value {
  public:
    enum class Kind : uint8_t {
        Null,
        Bool,
        SInt,
        UInt,
        Float,
        Double,
        String,
        Blob,
        Enum,
        Bitmask,
        Array,
        Struct,
        Pointer,
        Repr,
        WString,
    };

    Value() = default;
    static Value null() { return Value(); }
    static Value boolean(bool b);
    static Value sint(int64_t v);
    static Value uint(uint64_t v);
    static Value f32(float v);
    static Value f64(double v);
    static Value string(std::string s);
    static Value blob(std::string bytes);
    static Value enumeration(const EnumSig* sig, int64_t v);
    static Value bitmask(const BitmaskSig* sig, uint64_t v);
    static Value array(std::vector<Value> elems);
    static Value structure(const StructSig* sig, std::vector<Value> members);
    static Value pointer(uint64_t address);
    static Value repr(Value human, Value machine);
    static Value wstring(std::u32string s);

    Kind kind() const { return kind_; }
    bool is_null() const { return kind_ == Kind::Null; }

    // Numeric views. Integers, enums, bitmasks, booleans, pointers and null
    // convert; a string or array is a type error naming `what`.
    int64_t to_int(std::string_view what = "value") const;
    uint64_t to_uint(std::string_view what = "value") const;
    double to_double(std::string_view what = "value") const;
    float to_float(std::string_view what = "value") const {
        return static_cast<float>(to_double(what));
    }

    bool as_bool() const { return b_; }
    int64_t as_sint() const { return i_; }
    uint64_t as_uint() const { return u_; }
    float as_float() const { return f_; }
    double as_double() const { return d_; }
    // String and blob bytes.
    const std::string& bytes() const { return str_; }
    const std::u32string& wide() const { return wstr_; }
    const std::vector<Value>& elems() const { return elems_; }
    std::vector<Value>& elems() { return elems_; }
    const EnumSig* enum_sig() const { return enum_sig_; }
    const BitmaskSig* bitmask_sig() const { return bitmask_sig_; }
    const StructSig* struct_sig() const { return struct_sig_; }
    // Repr: the machine value is what a replayer uses.
    const Value& human() const { return elems_.at(0); }
    const Value& machine() const { return elems_.at(1); }

    std::span<const uint8_t> blob_span() const {
        return {reinterpret_cast<const uint8_t*>(str_.data()), str_.size()};
    }

    // Structural equality (signatures compared by content).
    bool operator==(const Value& o) const;

    // apitrace-dump-like text, for error messages and `gpusim info`.
    std::string to_string(size_t max_elems = 16) const;

  private:
    Kind kind_ = Kind::Null;
    bool b_ = false;
    int64_t i_ = 0;
    uint64_t u_ = 0;
    float f_ = 0;
    double d_ = 0;
    std::string str_;
    std::u32string wstr_;
    std::vector<Value> elems_;
    const EnumSig* enum_sig_ = nullptr;
    const BitmaskSig* bitmask_sig_ = nullptr;
    const StructSig* struct_sig_ = nullptr;
};

struct Call {
    enum Flags : uint32_t {
        Fake = 1u << 0,        // inserted by apitrace (FLAG_FAKE), e.g. the make-current viewport
        Incomplete = 1u << 1,  // entered but never left before the trace ended
    };

    uint64_t no = 0;
    uint64_t thread = 0;
    const FunctionSig* sig = nullptr;
    std::vector<Value> args;
    Value ret;
    bool has_ret = false;
    uint32_t flags = 0;
    std::vector<const StackFrame*> backtrace;

    const std::string& name() const;
    size_t num_args() const { return args.size(); }
    // The argument at `index`; a missing one is an error naming the call.
    const Value& arg(size_t index) const;
    // "123 glFoo(a = 1, b = GL_BAR)".
    std::string to_string(size_t max_elems = 8) const;
};

bool same_call(const Call& a, const Call& b);

}  // namespace gpusim::trace
