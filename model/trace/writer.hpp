#pragma once

// Writes apitrace traces (format version 6, snappy container), byte-compatible
// with what apitrace 11 writes: signatures are defined at first use and
// referenced by id after. Used to build synthetic traces and for round trips.

#include <fstream>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "trace/value.hpp"

namespace gpusim::trace {

class Writer {
  public:
    // `chunk_size` is the uncompressed size of each snappy chunk; apitrace
    // uses 1 MiB. Small sizes are for testing values that straddle chunks.
    explicit Writer(const std::string& path,
                    const std::map<std::string, std::string>& properties = {},
                    size_t chunk_size = 1u << 20);
    ~Writer();
    Writer(const Writer&) = delete;
    Writer& operator=(const Writer&) = delete;

    // Writes a whole call: an enter event with every argument, then its leave
    // event with the return value. Call numbers are implied by order, so
    // `call.no` is ignored; the number written is returned.
    uint64_t write(const Call& call);

    // Lower-level events, for interleaving calls of several threads.
    uint64_t enter(const FunctionSig& sig, uint64_t thread, const std::vector<Value>& args,
                   uint32_t flags = 0);
    void leave(uint64_t call_no, const Value* ret);

    void close();

  private:
    void byte(uint8_t b);
    void uint(uint64_t v);
    void string(const std::string& s);
    void raw(const void* p, size_t n);
    void value(const Value& v);
    void flush_chunk();

    std::ofstream out_;
    std::string path_;
    size_t chunk_size_;
    std::string buf_;
    uint64_t next_call_ = 0;
    std::set<uint64_t> functions_, enums_, bitmasks_, structs_;
};

}  // namespace gpusim::trace
