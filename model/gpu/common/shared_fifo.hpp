#pragma once

// A queue that several producers write: a shader core's input queue, which
// vertex fetch, the rasterizer and the tessellator deal warps into (a
// GPU's work distributor arbitrates between them), and the ROP's, which
// every core writes. sc_fifo admits one writer port; this channel admits
// any number, and keeps one reader.

#include <systemc>

#include <string>
#include <typeinfo>

namespace gpusim::gpu {

template <typename T>
class SharedFifo : public sc_core::sc_fifo<T> {
  public:
    SharedFifo(const char* name, int size) : sc_core::sc_fifo<T>(name, size) {}
    void register_port(sc_core::sc_port_base& port, const char* if_typename) override {
        const std::string nm(if_typename);
        if (nm == typeid(sc_core::sc_fifo_out_if<T>).name() ||
            nm == typeid(sc_core::sc_fifo_blocking_out_if<T>).name())
            return;
        sc_core::sc_fifo<T>::register_port(port, if_typename);
    }
};

}  // namespace gpusim::gpu
