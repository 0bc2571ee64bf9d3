#pragma once

// The gpusim sub-commands. Each registers itself on the CLI11 app and
// returns the exit status when run.

#include <CLI/CLI.hpp>

#include <functional>
#include <string>
#include <vector>

#include "config/config.hpp"

namespace gpusim::app {

using Runner = std::function<int()>;

// --config and --set, shared by the commands that take a GPU config.
struct ConfigOptions {
    std::string file;
    std::vector<std::string> sets;
    void add(CLI::App* cmd);
    config::GpuConfig build() const;  // defaults, then the file, then each --set in order
};

Runner add_info(CLI::App& app);
Runner add_convert(CLI::App& app);
Runner add_shader(CLI::App& app);
Runner add_run(CLI::App& app);
Runner add_compare(CLI::App& app);
Runner add_config(CLI::App& app);
Runner add_dram(CLI::App& app);
Runner add_sweep(CLI::App& app);
Runner add_regress(CLI::App& app);

}  // namespace gpusim::app
