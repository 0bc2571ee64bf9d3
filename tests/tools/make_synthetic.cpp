// Writes the synthetic traces of tests/support/synthetic.hpp, for
// analysis/speed_accuracy.py and for anyone who wants to run them:
//   make_synthetic DIR    writes DIR/{bandwidth,shader,contention,phases,overdraw,latency}.trace

#include <cstdio>
#include <filesystem>

#include "support/synthetic.hpp"

int main(int argc, char** argv) {
    if (argc != 2) {
        std::fprintf(stderr, "usage: make_synthetic DIR\n");
        return 2;
    }
    namespace fs = std::filesystem;
    const fs::path d = argv[1];
    fs::create_directories(d);
    using namespace gpusim::test;
    write_bandwidth_scene((d / "bandwidth.trace").string());
    write_shader_scene((d / "shader.trace").string());
    write_contention_scene((d / "contention.trace").string());
    write_phase_scene((d / "phases.trace").string());
    write_overdraw_scene((d / "overdraw.trace").string());
    write_latency_scene((d / "latency.trace").string());
    std::printf("wrote 6 traces to %s\n", d.c_str());
    return 0;
}
