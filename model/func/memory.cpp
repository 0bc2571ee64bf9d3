#include "func/memory.hpp"

#include <sys/mman.h>

#include "common/error.hpp"

namespace gpusim::func {

GpuMemory::GpuMemory() {
    void* p = mmap(nullptr, kSize, PROT_READ | PROT_WRITE,
                   MAP_PRIVATE | MAP_ANONYMOUS | MAP_NORESERVE, -1, 0);
    if (p == MAP_FAILED)
        fail("cannot reserve {} GiB of address space for the simulated GPU memory", kSize >> 30);
    base_ = static_cast<uint8_t*>(p);
}

GpuMemory::~GpuMemory() {
    munmap(base_, kSize);
}

uint8_t* GpuMemory::at(uint64_t address, uint64_t bytes) {
    if (!contains(address, bytes))
        fail("GPU memory access of {} bytes at 0x{:x} is outside the simulated memory", bytes,
             address);
    return base_ + (address - kBase);
}

}  // namespace gpusim::func
