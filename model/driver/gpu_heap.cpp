#include "driver/gpu_heap.hpp"

#include "common/error.hpp"

namespace gpusim::driver {

GpuHeap::GpuHeap(uint64_t base, uint64_t size) {
    if (base == 0 || size == 0) fail("GPU heap needs a non-zero base and size");
    free_[base] = size;
}

uint64_t GpuHeap::allocate(uint64_t bytes, uint64_t alignment) {
    if (bytes == 0) bytes = 1;
    if (alignment == 0 || (alignment & (alignment - 1)))
        fail("GPU heap alignment {} is not a power of two", alignment);
    bytes = (bytes + 255) & ~uint64_t(255);
    for (auto it = free_.begin(); it != free_.end(); ++it) {
        const uint64_t start = it->first, size = it->second;
        const uint64_t aligned = (start + alignment - 1) & ~(alignment - 1);
        if (aligned + bytes > start + size) continue;
        free_.erase(it);
        if (aligned > start) free_[start] = aligned - start;
        if (aligned + bytes < start + size) free_[aligned + bytes] = start + size - aligned - bytes;
        used_[aligned] = bytes;
        in_use_ += bytes;
        peak_ = std::max(peak_, in_use_);
        return aligned;
    }
    fail("simulated GPU memory is full: {} bytes requested, {} in use", bytes, in_use_);
}

void GpuHeap::free(uint64_t address) {
    auto it = used_.find(address);
    if (it == used_.end())
        fail("GPU heap: free of address 0x{:x}, which is not allocated", address);
    uint64_t start = it->first, size = it->second;
    in_use_ -= size;
    used_.erase(it);
    auto next = free_.lower_bound(start);
    if (next != free_.end() && next->first == start + size) {
        size += next->second;
        free_.erase(next);
    }
    auto prev = free_.lower_bound(start);
    if (prev != free_.begin()) {
        --prev;
        if (prev->first + prev->second == start) {
            start = prev->first;
            size += prev->second;
            free_.erase(prev);
        }
    }
    free_[start] = size;
}

}  // namespace gpusim::driver
