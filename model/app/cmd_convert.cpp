// gpusim convert TRACE -o FILE.gcs: the driver's GPU command stream, saved.

#include <fmt/core.h>

#include "app/commands.hpp"
#include "driver/gl_driver.hpp"
#include "gcs/stream.hpp"

namespace gpusim::app {

Runner add_convert(CLI::App& app) {
    auto* cmd =
        app.add_subcommand("convert", "Translate a trace into a GPU command stream file (.gcs)");
    struct Opts {
        std::string trace, out;
        bool allow_unsupported = false;
        uint16_t tile_w = 8, tile_h = 8;
    };
    auto o = std::make_shared<Opts>();
    cmd->add_option("trace", o->trace, "apitrace .trace file")->required();
    cmd->add_option("-o,--output", o->out, "command stream file to write")->required();
    cmd->add_flag("--allow-unsupported", o->allow_unsupported,
                  "skip calls the driver does not implement (counted) instead of stopping");
    cmd->add_option("--tile-width", o->tile_w,
                    "texture and surface tile width in texels (power of two)");
    cmd->add_option("--tile-height", o->tile_h,
                    "texture and surface tile height in texels (power of two)");
    return [o] {
        gcs::StreamWriter w(o->out);
        driver::DriverOptions opts;
        opts.allow_unsupported = o->allow_unsupported;
        opts.tile = {o->tile_w, o->tile_h};
        auto st = driver::replay_trace(o->trace, w, opts);
        w.close();
        fmt::print("{}: {} frames, {} packets\n", o->out, st.frames.size(), w.packets_written());
        for (const auto& [name, u] : st.unsupported)
            fmt::print("warning: skipped {} unsupported {} calls (first at call {})\n", u.count,
                       name, u.first_call);
        return 0;
    };
}

}  // namespace gpusim::app
