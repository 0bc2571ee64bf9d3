#include "trace/writer.hpp"

#include <snappy.h>

#include "common/error.hpp"
#include "trace/parser.hpp"

namespace gpusim::trace {

Writer::Writer(const std::string& path, const std::map<std::string, std::string>& properties,
               size_t chunk_size)
    : path_(path), chunk_size_(chunk_size ? chunk_size : 1) {
    out_.open(path, std::ios::binary | std::ios::trunc);
    if (!out_) fail("{}: cannot create trace file", path);
    out_.write("at", 2);
    uint(kMaxTraceVersion);  // format version
    uint(kMaxTraceVersion);  // semantic version
    for (const auto& [name, value] : properties) {
        if (name.empty()) fail("{}: trace property names must not be empty", path);
        string(name);
        string(value);
    }
    string("");
}

Writer::~Writer() {
    try {
        close();
    } catch (...) {
    }
}

void Writer::close() {
    if (!out_.is_open()) return;
    flush_chunk();
    out_.close();
    if (!out_) fail("{}: error while writing the trace", path_);
}

void Writer::flush_chunk() {
    if (buf_.empty()) return;
    std::string compressed;
    snappy::Compress(buf_.data(), buf_.size(), &compressed);
    const auto n = static_cast<uint32_t>(compressed.size());
    const unsigned char len[4] = {static_cast<unsigned char>(n), static_cast<unsigned char>(n >> 8),
                                  static_cast<unsigned char>(n >> 16),
                                  static_cast<unsigned char>(n >> 24)};
    out_.write(reinterpret_cast<const char*>(len), 4);
    out_.write(compressed.data(), static_cast<std::streamsize>(compressed.size()));
    buf_.clear();
}

void Writer::raw(const void* p, size_t n) {
    const char* c = static_cast<const char*>(p);
    while (n) {
        size_t room = chunk_size_ - buf_.size();
        size_t take = std::min(room, n);
        buf_.append(c, take);
        c += take;
        n -= take;
        if (buf_.size() == chunk_size_) flush_chunk();
    }
}

void Writer::byte(uint8_t b) {
    raw(&b, 1);
}

void Writer::uint(uint64_t v) {
    uint8_t bytes[10];
    size_t n = 0;
    do {
        uint8_t b = v & 0x7f;
        v >>= 7;
        if (v) b |= 0x80;
        bytes[n++] = b;
    } while (v);
    raw(bytes, n);
}

void Writer::string(const std::string& s) {
    uint(s.size());
    raw(s.data(), s.size());
}

void Writer::value(const Value& v) {
    using K = Value::Kind;
    switch (v.kind()) {
        case K::Null:
            byte(static_cast<uint8_t>(Wire::Null));
            return;
        case K::Bool:
            byte(static_cast<uint8_t>(v.as_bool() ? Wire::True : Wire::False));
            return;
        case K::SInt:
            if (v.as_sint() <= 0) {  // apitrace writes non-negative signed values as unsigned
                byte(static_cast<uint8_t>(Wire::SInt));
                uint(static_cast<uint64_t>(-v.as_sint()));
            } else {
                byte(static_cast<uint8_t>(Wire::UInt));
                uint(static_cast<uint64_t>(v.as_sint()));
            }
            return;
        case K::UInt:
            byte(static_cast<uint8_t>(Wire::UInt));
            uint(v.as_uint());
            return;
        case K::Float: {
            byte(static_cast<uint8_t>(Wire::Float));
            float f = v.as_float();
            raw(&f, sizeof f);
            return;
        }
        case K::Double: {
            byte(static_cast<uint8_t>(Wire::Double));
            double d = v.as_double();
            raw(&d, sizeof d);
            return;
        }
        case K::String:
            byte(static_cast<uint8_t>(Wire::String));
            string(v.bytes());
            return;
        case K::Blob:
            byte(static_cast<uint8_t>(Wire::Blob));
            string(v.bytes());
            return;
        case K::Enum: {
            const EnumSig* sig = v.enum_sig();
            if (!sig) fail("{}: an enum value needs its signature", path_);
            byte(static_cast<uint8_t>(Wire::Enum));
            uint(sig->id);
            if (enums_.insert(sig->id).second) {
                uint(sig->values.size());
                for (const auto& [name, ev] : sig->values) {
                    string(name);
                    value(Value::sint(ev));
                }
            }
            value(Value::sint(v.as_sint()));
            return;
        }
        case K::Bitmask: {
            const BitmaskSig* sig = v.bitmask_sig();
            if (!sig) fail("{}: a bitmask value needs its signature", path_);
            byte(static_cast<uint8_t>(Wire::Bitmask));
            uint(sig->id);
            if (bitmasks_.insert(sig->id).second) {
                uint(sig->flags.size());
                for (const auto& [name, flag] : sig->flags) {
                    string(name);
                    uint(flag);
                }
            }
            uint(v.as_uint());
            return;
        }
        case K::Array:
            byte(static_cast<uint8_t>(Wire::Array));
            uint(v.elems().size());
            for (const auto& e : v.elems()) value(e);
            return;
        case K::Struct: {
            const StructSig* sig = v.struct_sig();
            if (!sig) fail("{}: a struct value needs its signature", path_);
            if (sig->member_names.size() != v.elems().size())
                fail("{}: struct {} has {} members but the value has {}", path_, sig->name,
                     sig->member_names.size(), v.elems().size());
            byte(static_cast<uint8_t>(Wire::Struct));
            uint(sig->id);
            if (structs_.insert(sig->id).second) {
                string(sig->name);
                uint(sig->member_names.size());
                for (const auto& m : sig->member_names) string(m);
            }
            for (const auto& e : v.elems()) value(e);
            return;
        }
        case K::Pointer:
            byte(static_cast<uint8_t>(Wire::Opaque));
            uint(v.as_uint());
            return;
        case K::Repr:
            byte(static_cast<uint8_t>(Wire::Repr));
            value(v.human());
            value(v.machine());
            return;
        case K::WString:
            byte(static_cast<uint8_t>(Wire::WString));
            uint(v.wide().size());
            for (char32_t c : v.wide()) uint(static_cast<uint64_t>(c));
            return;
    }
}

uint64_t Writer::enter(const FunctionSig& sig, uint64_t thread, const std::vector<Value>& args,
                       uint32_t flags) {
    byte(0x00);  // enter
    uint(thread);
    uint(sig.id);
    if (functions_.insert(sig.id).second) {
        string(sig.name);
        uint(sig.arg_names.size());
        for (const auto& a : sig.arg_names) string(a);
    }
    for (size_t i = 0; i < args.size(); ++i) {
        byte(0x01);  // argument
        uint(i);
        value(args[i]);
    }
    if (flags & Call::Fake) {
        byte(0x05);
        uint(1);
    }
    byte(0x00);  // end of details
    return next_call_++;
}

void Writer::leave(uint64_t call_no, const Value* ret) {
    byte(0x01);  // leave
    uint(call_no);
    if (ret) {
        byte(0x02);
        value(*ret);
    }
    byte(0x00);
}

uint64_t Writer::write(const Call& call) {
    if (!call.sig) fail("{}: a call needs its function signature", path_);
    uint64_t no = enter(*call.sig, call.thread, call.args, call.flags);
    if (!(call.flags & Call::Incomplete)) leave(no, call.has_ret ? &call.ret : nullptr);
    return no;
}

}  // namespace gpusim::trace
