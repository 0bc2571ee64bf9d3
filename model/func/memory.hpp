#pragma once

// The contents of simulated GPU memory: one flat range of the address space
// the driver allocates from, reserved with mmap so that untouched pages cost
// nothing. Reads of never-written memory return zeros.

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <utility>
#include <vector>

namespace gpusim::func {

class GpuMemory {
  public:
    static constexpr uint64_t kBase = 0x100000000ull;
    static constexpr uint64_t kSize = 1ull << 35;
    // The driver's heap is the first 16 GiB; command buffers follow it.
    static constexpr uint64_t kCommandBase = kBase + (1ull << 34);

    GpuMemory();
    ~GpuMemory();
    GpuMemory(const GpuMemory&) = delete;
    GpuMemory& operator=(const GpuMemory&) = delete;

    // A pointer to `bytes` bytes at `address`; Error if outside the memory.
    uint8_t* at(uint64_t address, uint64_t bytes);
    const uint8_t* at(uint64_t address, uint64_t bytes) const {
        return const_cast<GpuMemory*>(this)->at(address, bytes);
    }
    void write(uint64_t address, const void* src, uint64_t bytes) {
        std::memcpy(at(address, bytes), src, bytes);
    }
    void read(uint64_t address, void* dst, uint64_t bytes) const {
        std::memcpy(dst, at(address, bytes), bytes);
    }
    bool contains(uint64_t address, uint64_t bytes) const {
        return address >= kBase && bytes <= kSize && address - kBase <= kSize - bytes;
    }

  private:
    uint8_t* base_ = nullptr;
};

// Address ranges [first, second) of GPU memory: what a piece of work reads
// or writes, for the ordering of work in flight together.
class MemoryRanges {
  public:
    void add(uint64_t address, uint64_t bytes) {
        if (bytes) r_.emplace_back(address, address + bytes);
    }
    bool overlaps(uint64_t address, uint64_t bytes) const {
        for (const auto& [a, b] : r_)
            if (address < b && a < address + bytes) return true;
        return false;
    }
    bool overlaps(const MemoryRanges& o) const {
        for (const auto& [a, b] : o.r_)
            if (overlaps(a, b - a)) return true;
        return false;
    }
    bool empty() const { return r_.empty(); }
    const std::vector<std::pair<uint64_t, uint64_t>>& ranges() const { return r_; }

  private:
    std::vector<std::pair<uint64_t, uint64_t>> r_;
};

}  // namespace gpusim::func
