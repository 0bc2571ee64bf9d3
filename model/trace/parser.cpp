#include "trace/parser.hpp"

#include <cstring>

#include "common/error.hpp"

namespace gpusim::trace {

namespace {

enum Event : int { kEnter = 0x00, kLeave = 0x01 };
enum Detail : int {
    kEnd = 0x00,
    kArg = 0x01,
    kRet = 0x02,
    kThread = 0x03,
    kBacktrace = 0x04,
    kFlags = 0x05,
};
enum FrameDetail : int {
    kFrameEnd = 0x00,
    kModule = 0x01,
    kFunction = 0x02,
    kFilename = 0x03,
    kLine = 0x04,
    kOffset = 0x05,
};
constexpr uint32_t kWireFlagFake = 1u << 0;
// Signature ids are small consecutive integers in every trace apitrace
// writes; a huge id is corruption, not a reason to allocate gigabytes.
constexpr uint64_t kMaxSigId = 1u << 22;

template <typename T>
T* lookup(std::vector<std::unique_ptr<T>>& table, uint64_t id) {
    if (id >= table.size()) table.resize(id + 1);
    return table[id].get();
}

}  // namespace

Parser::Parser(const std::string& path) : in_(path) {
    int first = in_.getc();
    if (first < 0) fail("{}: empty trace: no version number after the container header", path);
    // read_uint() without the first byte already consumed:
    uint64_t v = static_cast<uint64_t>(first & 0x7f);
    unsigned shift = 7;
    int c = first;
    while (c & 0x80) {
        c = byte();
        if (shift > 63) corrupt("malformed version number");
        v |= static_cast<uint64_t>(c & 0x7f) << shift;
        shift += 7;
    }
    version_ = v;
    if (version_ > kMaxTraceVersion) {
        fail(
            "{}: trace format version {} is newer than this reader knows (up to {}); capture "
            "with an older apitrace, or convert it with `apitrace repack` from an apitrace that "
            "writes version {}",
            path, version_, kMaxTraceVersion, kMaxTraceVersion);
    }
    semantic_version_ = version_;
    if (version_ >= 6) {
        semantic_version_ = read_uint();
        if (semantic_version_ > version_)
            corrupt(fmt::format("semantic version {} is above the format version {}",
                                semantic_version_, version_));
        // Properties: name/value string pairs, ended by an empty name.
        while (true) {
            std::string name = read_string();
            if (name.empty()) break;
            properties_[name] = read_string();
        }
    }
}

void Parser::truncated(const char* inside) {
    std::string where;
    if (current_) where = fmt::format(" inside call {} {}", current_->no, current_->name());
    fail("{}: truncated trace: the data ends{} while reading {} (decompressed offset {})",
         in_.path(), where, inside, in_.uncompressed_offset());
}

void Parser::corrupt(const std::string& why) {
    std::string where;
    if (current_) where = fmt::format(" in call {} {}", current_->no, current_->name());
    fail("{}: corrupt trace{}: {} (decompressed offset {})", in_.path(), where, why,
         in_.uncompressed_offset());
}

int Parser::byte() {
    int c = in_.getc();
    if (c < 0) truncated("a value");
    return c;
}

uint64_t Parser::read_uint() {
    uint64_t v = 0;
    unsigned shift = 0;
    int c;
    do {
        c = in_.getc();
        if (c < 0) truncated("an integer");
        if (shift > 63) corrupt("integer longer than 64 bits");
        v |= static_cast<uint64_t>(c & 0x7f) << shift;
        shift += 7;
    } while (c & 0x80);
    return v;
}

int64_t Parser::read_sint() {
    int c = byte();
    if (c == static_cast<int>(Wire::SInt)) return -static_cast<int64_t>(read_uint());
    if (c == static_cast<int>(Wire::UInt)) return static_cast<int64_t>(read_uint());
    corrupt(fmt::format("expected an integer value, got type 0x{:02x}", c));
}

std::string Parser::read_string() {
    uint64_t n = read_uint();
    // Grow with the data actually present, so a corrupt length cannot make
    // us allocate more than the file holds.
    std::string s;
    constexpr size_t kStep = 1u << 20;
    while (n) {
        size_t take = std::min<uint64_t>(n, kStep);
        size_t at = s.size();
        s.resize(at + take);
        if (!in_.read(s.data() + at, take)) truncated("a string or blob");
        n -= take;
    }
    return s;
}

float Parser::read_float() {
    float f;
    if (!in_.read(&f, sizeof f)) truncated("a float");
    return f;
}

double Parser::read_double() {
    double d;
    if (!in_.read(&d, sizeof d)) truncated("a double");
    return d;
}

const FunctionSig* Parser::function_sig() {
    uint64_t id = read_uint();
    if (id > kMaxSigId) corrupt(fmt::format("function signature id {} out of range", id));
    if (FunctionSig* sig = lookup(functions_, id)) return sig;
    auto sig = std::make_unique<FunctionSig>();
    sig->id = id;
    sig->name = read_string();
    uint64_t n = read_uint();
    if (n > 4096) corrupt(fmt::format("function {} has {} arguments", sig->name, n));
    for (uint64_t i = 0; i < n; ++i) sig->arg_names.push_back(read_string());
    functions_[id] = std::move(sig);
    return functions_[id].get();
}

const EnumSig* Parser::enum_sig() {
    uint64_t id = read_uint();
    if (id > kMaxSigId) corrupt(fmt::format("enum signature id {} out of range", id));
    if (EnumSig* sig = lookup(enums_, id)) return sig;
    auto sig = std::make_unique<EnumSig>();
    sig->id = id;
    uint64_t n = read_uint();
    for (uint64_t i = 0; i < n; ++i) {
        std::string name = read_string();
        int64_t v = read_sint();
        sig->values.emplace_back(std::move(name), v);
    }
    enums_[id] = std::move(sig);
    return enums_[id].get();
}

// Before version 3 an enum signature held a single name/value pair.
const EnumSig* Parser::old_enum_sig() {
    uint64_t id = read_uint();
    if (id > kMaxSigId) corrupt(fmt::format("enum signature id {} out of range", id));
    if (EnumSig* sig = lookup(enums_, id)) return sig;
    auto sig = std::make_unique<EnumSig>();
    sig->id = id;
    std::string name = read_string();
    int64_t v = read_sint();
    sig->values.emplace_back(std::move(name), v);
    enums_[id] = std::move(sig);
    return enums_[id].get();
}

const BitmaskSig* Parser::bitmask_sig() {
    uint64_t id = read_uint();
    if (id > kMaxSigId) corrupt(fmt::format("bitmask signature id {} out of range", id));
    if (BitmaskSig* sig = lookup(bitmasks_, id)) return sig;
    auto sig = std::make_unique<BitmaskSig>();
    sig->id = id;
    uint64_t n = read_uint();
    for (uint64_t i = 0; i < n; ++i) {
        std::string name = read_string();
        uint64_t v = read_uint();
        sig->flags.emplace_back(std::move(name), v);
    }
    bitmasks_[id] = std::move(sig);
    return bitmasks_[id].get();
}

const StructSig* Parser::struct_sig() {
    uint64_t id = read_uint();
    if (id > kMaxSigId) corrupt(fmt::format("struct signature id {} out of range", id));
    if (StructSig* sig = lookup(structs_, id)) return sig;
    auto sig = std::make_unique<StructSig>();
    sig->id = id;
    sig->name = read_string();
    uint64_t n = read_uint();
    if (n > 4096) corrupt(fmt::format("struct {} has {} members", sig->name, n));
    for (uint64_t i = 0; i < n; ++i) sig->member_names.push_back(read_string());
    structs_[id] = std::move(sig);
    return structs_[id].get();
}

const StackFrame* Parser::stack_frame() {
    uint64_t id = read_uint();
    if (id > kMaxSigId) corrupt(fmt::format("stack frame id {} out of range", id));
    if (StackFrame* f = lookup(frames_, id)) return f;
    auto frame = std::make_unique<StackFrame>();
    frame->id = id;
    for (int c = byte(); c != kFrameEnd; c = byte()) {
        switch (c) {
            case kModule:
                frame->module = read_string();
                break;
            case kFunction:
                frame->function = read_string();
                break;
            case kFilename:
                frame->filename = read_string();
                break;
            case kLine:
                frame->line = read_uint();
                frame->has_line = true;
                break;
            case kOffset:
                frame->offset = read_uint();
                frame->has_offset = true;
                break;
            default:
                corrupt(fmt::format("unknown backtrace detail 0x{:02x}", c));
        }
    }
    frames_[id] = std::move(frame);
    return frames_[id].get();
}

Value Parser::value(int depth) {
    if (depth > kMaxDepth) corrupt("values nested too deeply");
    int c = byte();
    switch (static_cast<Wire>(c)) {
        case Wire::Null:
            return Value::null();
        case Wire::False:
            return Value::boolean(false);
        case Wire::True:
            return Value::boolean(true);
        case Wire::SInt:
            return Value::sint(-static_cast<int64_t>(read_uint()));
        case Wire::UInt:
            return Value::uint(read_uint());
        case Wire::Float:
            return Value::f32(read_float());
        case Wire::Double:
            return Value::f64(read_double());
        case Wire::String:
            return Value::string(read_string());
        case Wire::Blob:
            return Value::blob(read_string());
        case Wire::Enum: {
            if (version_ >= 3) {
                const EnumSig* sig = enum_sig();
                int64_t v = read_sint();
                return Value::enumeration(sig, v);
            }
            const EnumSig* sig = old_enum_sig();
            return Value::enumeration(sig, sig->values.front().second);
        }
        case Wire::Bitmask: {
            const BitmaskSig* sig = bitmask_sig();
            return Value::bitmask(sig, read_uint());
        }
        case Wire::Array: {
            uint64_t n = read_uint();
            std::vector<Value> elems;
            // Each element takes at least one byte, so reserve only what the
            // file could hold.
            elems.reserve(std::min<uint64_t>(n, 1u << 16));
            for (uint64_t i = 0; i < n; ++i) elems.push_back(value(depth + 1));
            return Value::array(std::move(elems));
        }
        case Wire::Struct: {
            const StructSig* sig = struct_sig();
            std::vector<Value> members;
            members.reserve(sig->member_names.size());
            for (size_t i = 0; i < sig->member_names.size(); ++i)
                members.push_back(value(depth + 1));
            return Value::structure(sig, std::move(members));
        }
        case Wire::Opaque:
            return Value::pointer(read_uint());
        case Wire::Repr: {
            Value human = value(depth + 1);
            Value machine = value(depth + 1);
            return Value::repr(std::move(human), std::move(machine));
        }
        case Wire::WString: {
            uint64_t n = read_uint();
            std::u32string s;
            s.reserve(std::min<uint64_t>(n, 1u << 16));
            for (uint64_t i = 0; i < n; ++i) s.push_back(static_cast<char32_t>(read_uint()));
            return Value::wstring(std::move(s));
        }
    }
    corrupt(fmt::format("unknown value type 0x{:02x}", c));
}

void Parser::details(Call& call) {
    current_ = &call;
    while (true) {
        int c = in_.getc();
        if (c < 0) truncated("call details");
        switch (c) {
            case kEnd:
                current_ = nullptr;
                return;
            case kArg: {
                uint64_t index = read_uint();
                if (index > 4096) corrupt(fmt::format("argument index {} out of range", index));
                Value v = value();
                if (index >= call.args.size()) call.args.resize(index + 1);
                call.args[index] = std::move(v);
                break;
            }
            case kRet:
                call.ret = value();
                call.has_ret = true;
                break;
            case kThread:
                call.thread = read_uint();
                break;
            case kBacktrace: {
                uint64_t n = read_uint();
                if (n > 4096) corrupt(fmt::format("backtrace of {} frames", n));
                for (uint64_t i = 0; i < n; ++i) call.backtrace.push_back(stack_frame());
                break;
            }
            case kFlags: {
                uint64_t flags = read_uint();
                if (flags & kWireFlagFake) call.flags |= Call::Fake;
                break;
            }
            default:
                corrupt(fmt::format("unknown call detail 0x{:02x}", c));
        }
    }
}

void Parser::enter() {
    Call call;
    if (version_ >= 4) call.thread = read_uint();
    call.sig = function_sig();
    call.no = next_call_no_++;
    pending_.push_back(std::move(call));
    details(pending_.back());
}

bool Parser::leave(Call& out) {
    uint64_t no = read_uint();
    for (auto it = pending_.begin(); it != pending_.end(); ++it) {
        if (it->no == no) {
            details(*it);
            out = std::move(*it);
            pending_.erase(it);
            return true;
        }
    }
    // A leave without its enter: skip its details, as apitrace does.
    Call orphan;
    orphan.no = no;
    details(orphan);
    return false;
}

bool Parser::next(Call& call) {
    while (true) {
        int c = in_.getc();
        if (c < 0) {
            if (pending_.empty()) return false;
            call = std::move(pending_.front());
            pending_.pop_front();
            call.flags |= Call::Incomplete;
            return true;
        }
        if (c == kEnter) {
            enter();
        } else if (c == kLeave) {
            if (leave(call)) return true;
        } else {
            corrupt(fmt::format("unknown event 0x{:02x}", c));
        }
    }
}

}  // namespace gpusim::trace
