#include "gpu/common/ports.hpp"

namespace gpusim::gpu {

uint64_t Distributor::send(const WarpJob& j, const Clock& clk) {
    const Tick t0 = now_tick();
    const size_t n = size_t(cores_.size());
    for (;;) {
        for (size_t k = 0; k < n; ++k) {
            const size_t i = (next_ + k) % n;
            if (cores_[int(i)]->nb_write(j)) {
                next_ = i + 1;
                return clk.cycle_of(now_tick() - t0);
            }
        }
        sc_core::sc_event_or_list any;
        for (size_t i = 0; i < n; ++i) any |= cores_[int(i)]->data_read_event();
        sc_core::wait(any);
    }
}

void MemWaiter::request(MemTarget& t, const MemRequest& r, Tick at) {
    MemRequest q = r;
    q.sink = this;
    const Tick ready = t.request(q, at);
    if (ready == kNeverTick)
        ++outstanding_;
    else
        ready_ = std::max(ready_, ready);
}

void MemWaiter::wait_all() {
    while (outstanding_) sc_core::wait(ev_);
    wait_until(ready_);
    ready_ = 0;
}

void MemWaiter::mem_response(uint64_t, Tick at) {
    ready_ = std::max(ready_, at);
    if (--outstanding_ == 0) ev_.notify(sc_core::SC_ZERO_TIME);
}

}  // namespace gpusim::gpu
