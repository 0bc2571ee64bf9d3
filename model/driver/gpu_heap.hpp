#pragma once

// The driver's allocator for the simulated GPU address space. It hands out
// addresses only; the bytes live in the GPU's memory model, written through
// the command stream.

#include <cstddef>
#include <cstdint>
#include <map>

namespace gpusim::driver {

class GpuHeap {
  public:
    // [base, base + size) is the address space; 0 is never a valid address.
    GpuHeap(uint64_t base = 0x100000000ull, uint64_t size = 1ull << 34);

    // First fit; `alignment` must be a power of two. Errors when full.
    uint64_t allocate(uint64_t bytes, uint64_t alignment = 256);
    void free(uint64_t address);

    uint64_t bytes_in_use() const { return in_use_; }
    uint64_t peak_bytes() const { return peak_; }
    size_t allocations() const { return used_.size(); }

  private:
    std::map<uint64_t, uint64_t> free_;  // start -> size, coalesced
    std::map<uint64_t, uint64_t> used_;  // start -> size
    uint64_t in_use_ = 0, peak_ = 0;
};

}  // namespace gpusim::driver
