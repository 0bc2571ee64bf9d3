// gpusim: a cycle-approximate GPU simulator that replays apitrace captures.

#include <fmt/core.h>
#include <malloc.h>
#include <CLI/CLI.hpp>

#include <cstdio>
#include <map>
#include <memory>

#include "app/commands.hpp"
#include "common/error.hpp"
#include "shader/program_cache.hpp"

int main(int argc, char** argv) {
    // Memory freed stays with the process for the next allocation: a draw's
    // quad list, a frame's image and the like are large enough that glibc
    // would map them afresh each time (and unmap them when freed), and the
    // page faults of touching them again were 5% of a 1080p run (jellyfish
    // functional 1.14 -> 1.07 s, approximate 2.43 -> 2.37 s; peak RSS
    // +1-3 MB), and most of a run of many texture uploads (piglit's
    // streaming-texture-leak at functional: 149 -> 23 s; at approximate
    // 152 -> 145 s, peak RSS 286 -> 310 MB). Allocations above 256 MiB are
    // still mapped on their own.
    mallopt(M_MMAP_THRESHOLD, 256 << 20);
    mallopt(M_TRIM_THRESHOLD, 1 << 30);
    CLI::App app{"gpusim: replays apitrace captures of OpenGL ES programs on a model of a GPU"};
    app.require_subcommand(1);
    std::map<CLI::App*, gpusim::app::Runner> runners;
    auto add = [&](auto fn) {
        auto before = app.get_subcommands({});
        auto runner = fn(app);
        auto after = app.get_subcommands({});
        runners[after.back()] = std::move(runner);
    };
    add(gpusim::app::add_info);
    add(gpusim::app::add_convert);
    add(gpusim::app::add_run);
    add(gpusim::app::add_compare);
    add(gpusim::app::add_shader);
    add(gpusim::app::add_config);
    add(gpusim::app::add_dram);
    add(gpusim::app::add_sweep);
    add(gpusim::app::add_regress);
    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        return app.exit(e);
    }
    // Shaders compiled by an earlier run are read back (program_cache.hpp).
    std::unique_ptr<gpusim::shader::DiskCache> shader_cache;
    if (auto dir = gpusim::shader::cache_dir_from_environment()) {
        std::string fingerprint = gpusim::shader::build_fingerprint();
        if (!fingerprint.empty()) {
            shader_cache = std::make_unique<gpusim::shader::DiskCache>(std::move(*dir),
                                                                       std::move(fingerprint));
            gpusim::shader::set_disk_cache(shader_cache.get());
        }
    }
    try {
        for (auto* sub : app.get_subcommands()) {
            auto it = runners.find(sub);
            if (it != runners.end()) return it->second();
        }
    } catch (const gpusim::Error& e) {
        fmt::print(stderr, "gpusim: error: {}\n", e.what());
        return 1;
    } catch (const std::bad_alloc&) {
        fmt::print(stderr, "gpusim: error: out of memory\n");
        return 1;
    }
    return 0;
}
