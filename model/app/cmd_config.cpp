// gpusim config: every parameter with its unit, default and description;
// or a config's full set of values.

#include <fmt/core.h>

#include "app/commands.hpp"

namespace gpusim::app {

Runner add_config(CLI::App& app) {
    auto* cmd = app.add_subcommand(
        "config", "List the GPU parameters, or print the values a config gives them");
    struct Opts {
        bool list = false, dump = false;
        ConfigOptions cfg;
    };
    auto o = std::make_shared<Opts>();
    cmd->add_flag("--list", o->list,
                  "every parameter: key, type, unit, default, range and description");
    cmd->add_flag("--dump", o->dump, "every parameter's value under --config and --set, as YAML");
    o->cfg.add(cmd);
    return [o] {
        if (o->dump) {
            fmt::print("{}", config::dump(o->cfg.build()));
            return 0;
        }
        fmt::print("{:<30} {:<5} {:>14} {:<18} {}\n", "parameter", "type", "default", "unit",
                   "description");
        for (const auto& p : config::parameters()) {
            std::string range;
            if (p.type == "int" || p.type == "real")
                range = fmt::format(" [{} .. {}]", p.min, p.max);
            fmt::print("{:<30} {:<5} {:>14} {:<18} {}{}\n", p.key, p.type, p.default_text, p.unit,
                       p.description, range);
        }
        fmt::print("\nbuilt-in configs (--config NAME):");
        for (const auto& n : config::config_names()) fmt::print(" {}", n);
        fmt::print("\n");
        return 0;
    };
}

}  // namespace gpusim::app
