#pragma once

// Streaming reader of apitrace's binary trace format (docs/FORMAT.markdown,
// versions 0 to 6; version 6 adds a semantic version and a block of
// properties such as process.name after the version number).

#include <deque>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "trace/snappy_file.hpp"
#include "trace/value.hpp"

namespace gpusim::trace {

// The newest format version this reader knows.
inline constexpr uint64_t kMaxTraceVersion = 6;

class Parser {
  public:
    // Opens the trace and reads its header. Errors name the file.
    explicit Parser(const std::string& path);
    Parser(const Parser&) = delete;
    Parser& operator=(const Parser&) = delete;

    // Reads the next complete call, in the order calls were left (as apitrace's
    // own parser returns them). Returns false at the end of the trace. Calls
    // that were entered but never left come last, flagged Call::Incomplete.
    bool next(Call& call);

    uint64_t version() const { return version_; }
    uint64_t semantic_version() const { return semantic_version_; }
    const std::map<std::string, std::string>& properties() const { return properties_; }
    const std::string& path() const { return in_.path(); }
    uint64_t file_size() const { return in_.file_size(); }
    uint64_t bytes_decompressed() const { return in_.uncompressed_offset(); }
    uint64_t compressed_offset() const { return in_.compressed_offset(); }
    size_t num_function_sigs() const { return functions_.size(); }

  private:
    enum : int { kMaxDepth = 64 };

    [[noreturn]] void truncated(const char* inside);
    [[noreturn]] void corrupt(const std::string& why);
    int byte();  // next byte; EOF is a truncation error
    uint64_t read_uint();
    int64_t read_sint();  // enum values: a SInt or UInt value
    std::string read_string();
    float read_float();
    double read_double();

    const FunctionSig* function_sig();
    const EnumSig* enum_sig();
    const EnumSig* old_enum_sig();
    const BitmaskSig* bitmask_sig();
    const StructSig* struct_sig();
    const StackFrame* stack_frame();

    void enter();
    bool leave(Call& out);
    void details(Call& call);
    Value value(int depth = 0);

    SnappyReader in_;
    uint64_t version_ = 0;
    uint64_t semantic_version_ = 0;
    std::map<std::string, std::string> properties_;
    uint64_t next_call_no_ = 0;
    std::deque<Call> pending_;
    // Which call is being decoded, for error messages.
    const Call* current_ = nullptr;

    template <typename T>
    using SigTable = std::vector<std::unique_ptr<T>>;
    SigTable<FunctionSig> functions_;
    SigTable<EnumSig> enums_;
    SigTable<BitmaskSig> bitmasks_;
    SigTable<StructSig> structs_;
    SigTable<StackFrame> frames_;
};

}  // namespace gpusim::trace
