#pragma once

// The gpusim sub-commands. Each registers itself on the CLI11 app and
// returns the exit status when run.

#include <CLI/CLI.hpp>

#include <functional>

namespace gpusim::app {

using Runner = std::function<int()>;

Runner add_info(CLI::App& app);
Runner add_convert(CLI::App& app);
Runner add_shader(CLI::App& app);
Runner add_run(CLI::App& app);
Runner add_compare(CLI::App& app);

}  // namespace gpusim::app
