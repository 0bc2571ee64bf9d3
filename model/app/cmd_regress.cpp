// gpusim regress: runs a manifest of traces, configs and fidelity levels and
// compares each run's frames and key statistics with golden results.
//
//   root: ../..                      # trace and reference paths are relative to this,
//                                    # itself relative to the manifest's folder
//   golden: suite.golden.json        # relative to the manifest's folder
//   tolerance:                       # relative change allowed per statistic
//     cycles: 0.001                  # core cycles per frame
//     dram_bytes: 0.001              # DRAM bytes per frame
//     busy: 0.001                    # busy cycles per block over the run
//   runs:
//     - suite: traces/manifest.tsv   # every capture listed, with its Mesa frames
//       config: default
//       fidelity: approximate
//       name: in-order               # a suite's runs are NAME@LEVEL, with this:
//       NAME@LEVEL@in-order
//     - trace: traces/glmark2/terrain.trace
//       name: terrain-detailed
//       reference: traces/glmark2/terrain   # llvmpipe/ and softpipe/ frames
//       fidelity: detailed
//       set: [gpu.cores=8]
//
// Golden results per run and frame: a hash of the frame's pixels, the Mesa
// envelope verdict, cycles and DRAM bytes; per run, every block's busy cycles.

#include <fmt/core.h>
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "app/commands.hpp"
#include "app/frames.hpp"
#include "app/jobs.hpp"
#include "app/sweep.hpp"
#include "common/error.hpp"
#include "config/config.hpp"

namespace fs = std::filesystem;
using nlohmann::ordered_json;

namespace gpusim::app {

namespace {

struct Run {
    std::string name, trace, reference;
    std::string shown;  // the trace relative to the manifest's root, for the goldens
    std::vector<std::string> args;
};

struct Manifest {
    std::string path;
    fs::path golden;
    std::map<std::string, double> tolerance = {
        {"cycles", 0.001}, {"dram_bytes", 0.001}, {"busy", 0.001}};
    std::vector<Run> runs;
};

std::string at(const std::string& file, const YAML::Node& n) {
    return fmt::format("{} line {}", file, n.Mark().line + 1);
}

std::vector<std::string> scalars(const std::string& file, const YAML::Node& n, const char* key) {
    std::vector<std::string> out;
    if (n.IsScalar()) {
        out.push_back(n.as<std::string>());
    } else if (n.IsSequence()) {
        for (const auto& v : n) out.push_back(v.as<std::string>());
    } else {
        fail("{}: '{}' must be a value or a list", at(file, n), key);
    }
    return out;
}

Manifest read_manifest(const std::string& path, const std::vector<std::string>& extra_sets) {
    Manifest m;
    m.path = path;
    const YAML::Node root = sweep::load_yaml(path, "regression manifest");
    if (!root.IsMap() || !root["runs"] || !root["runs"].IsSequence())
        fail("{}: a regression manifest is a mapping with a 'runs' list", path);
    const fs::path here = fs::path(path).parent_path();
    fs::path base = here;
    for (const auto& kv : root) {
        const std::string k = kv.first.as<std::string>();
        if (k == "root") {
            base = here / kv.second.as<std::string>();
        } else if (k == "golden") {
            m.golden = here / kv.second.as<std::string>();
        } else if (k == "tolerance") {
            for (const auto& t : kv.second) {
                const std::string s = t.first.as<std::string>();
                if (!m.tolerance.count(s))
                    fail("{}: unknown tolerance '{}' (expected cycles, dram_bytes or busy)",
                         at(path, t.first), s);
                try {
                    m.tolerance[s] = t.second.as<double>();
                } catch (const YAML::Exception&) {
                    fail("{}: tolerance '{}' must be a number", at(path, t.second), s);
                }
            }
        } else if (k != "runs") {
            fail("{}: unknown key '{}' (expected root, golden, tolerance or runs)",
                 at(path, kv.first), k);
        }
    }
    if (m.golden.empty()) m.golden = fs::path(path).replace_extension(".golden.json");
    for (const auto& r : root["runs"]) {
        std::vector<std::string> args;
        std::string trace, name, reference, suite;
        for (const auto& kv : r) {
            const std::string k = kv.first.as<std::string>();
            if (k == "trace")
                trace = kv.second.as<std::string>();
            else if (k == "name")
                name = kv.second.as<std::string>();
            else if (k == "reference")
                reference = kv.second.as<std::string>();
            else if (k == "suite")
                suite = kv.second.as<std::string>();
            else if (k == "config")
                args.insert(args.end(), {"--config", kv.second.as<std::string>()});
            else if (k == "fidelity")
                args.insert(args.end(), {"--fidelity", kv.second.as<std::string>()});
            else if (k == "frames")
                args.insert(args.end(), {"--frames", kv.second.as<std::string>()});
            else if (k == "set")
                for (const auto& s : scalars(path, kv.second, "set"))
                    args.insert(args.end(), {"--set", s});
            else
                fail(
                    "{}: unknown run key '{}' (expected trace, suite, name, reference, config, "
                    "fidelity, frames or set)",
                    at(path, kv.first), k);
        }
        // Checked here, so a bad value fails before anything runs.
        config::GpuConfig c = config::defaults();
        try {
            for (size_t i = 0; i + 1 < args.size(); i += 2) {
                if (args[i] == "--config") config::load(c, args[i + 1]);
                if (args[i] == "--set") config::set(c, args[i + 1]);
                if (args[i] == "--fidelity") config::set(c, "sim.fidelity=" + args[i + 1]);
            }
        } catch (const Error& e) {
            fail("{}: {}", at(path, r), e.what());
        }
        for (const auto& s : extra_sets) args.insert(args.end(), {"--set", s});
        const std::string level = config::choice_name(c.fidelity);  // the run's name
        if (!suite.empty()) {
            const fs::path tsv = base / suite;
            std::ifstream in(tsv);
            if (!in) fail("{}: cannot read suite {}", at(path, r), tsv.string());
            std::string line;
            std::getline(in, line);  // header: name, trace, ...
            while (std::getline(in, line)) {
                if (line.empty()) continue;
                std::istringstream ls(line);
                std::string n, t;
                std::getline(ls, n, '\t');
                std::getline(ls, t, '\t');
                const fs::path tp = tsv.parent_path() / t;
                m.runs.push_back({n + "@" + level + (name.empty() ? "" : "@" + name),
                                  tp.lexically_normal().string(),
                                  (tp.parent_path() / tp.stem()).lexically_normal().string(),
                                  fs::relative(tp, base).generic_string(), args});
            }
        } else {
            if (trace.empty()) fail("{}: a run needs 'trace' or 'suite'", at(path, r));
            const fs::path tp = base / trace;
            m.runs.push_back(
                {name.empty() ? tp.stem().string() + "@" + level : name,
                 tp.lexically_normal().string(),
                 reference.empty() ? "" : (base / reference).lexically_normal().string(),
                 fs::relative(tp, base).generic_string(), args});
        }
    }
    std::map<std::string, int> seen;
    for (const auto& r : m.runs)
        if (seen[r.name]++) fail("{}: two runs are named '{}'; give one a 'name'", path, r.name);
    return m;
}

Manifest load_manifest(const std::string& path, const std::vector<std::string>& extra_sets) {
    try {
        return read_manifest(path, extra_sets);
    } catch (const YAML::Exception& e) {
        fail("{} line {}: {}", path, e.mark.line + 1, e.msg);
    }
}

std::string slurp(const fs::path& p) {
    return sweep::slurp(p.string());
}

uint64_t dram_bytes(const nlohmann::json& t) {
    uint64_t n = 0;
    for (const auto& [c, v] : t.at("bandwidth").at("dram_bytes").items())
        n += v.value("read", uint64_t(0)) + v.value("write", uint64_t(0));
    return n;
}

// The golden record of one finished run.
ordered_json result_of(const Run& run, const fs::path& dir) {
    const auto rep = nlohmann::json::parse(slurp(dir / "report.json"));
    ordered_json out;
    out["trace"] = run.shown;
    out["args"] = run.args;
    ordered_json frames = ordered_json::array();
    std::map<uint32_t, std::string> ours;
    for (const auto& [i, p] : list_images((dir / "frames").string(), ImageKind::Frames).images)
        ours[uint32_t(i)] = p;
    for (const auto& f : rep.at("frames")) {
        const uint32_t i = f.at("index");
        ordered_json jf;
        jf["index"] = i;
        const auto it = ours.find(i);
        if (it == ours.end()) fail("{}: frame {} was not written", dir.string(), i);
        const func::Image img = func::read_png(it->second);
        jf["image"] =
            sweep::hex64(sweep::fnv1a(img.rgb.data(), img.rgb.size(),
                                      sweep::fnv1a(&img.width, 4, sweep::fnv1a(&img.height, 4))));
        jf["mesa"] = "none";
        if (!run.reference.empty()) {
            const fs::path llvm = fs::path(run.reference) / "llvmpipe" / frame_name(i);
            const fs::path soft = fs::path(run.reference) / "softpipe" / frame_name(i);
            if (fs::exists(llvm)) {
                std::optional<func::Image> s;
                if (fs::exists(soft)) s = func::read_png(soft.string());
                jf["mesa"] =
                    judge(img, func::read_png(llvm.string()), s).matches ? "match" : "mismatch";
            }
        }
        if (!f.at("timing").is_null()) {
            jf["cycles"] = f.at("timing").at("core_cycles");
            jf["dram_bytes"] = dram_bytes(f.at("timing"));
        }
        frames.push_back(jf);
    }
    out["frames"] = frames;
    ordered_json busy = ordered_json::object();
    if (!rep.at("timing").is_null())
        for (const auto& [b, v] : rep.at("timing").at("blocks").items()) busy[b] = v.at("busy");
    out["busy"] = busy;
    return out;
}

struct Change {
    std::string run, where, stat, before, after, delta;
    bool regression;
};

double rel(double a, double b) {
    return b == 0 ? (a == 0 ? 0.0 : INFINITY) : std::fabs(a - b) / std::fabs(b);
}

void compare(const std::string& name, const ordered_json& old, const ordered_json& now,
             const Manifest& m, std::vector<Change>& out) {
    auto num = [&](const std::string& where, const std::string& stat, const ordered_json& a,
                   const ordered_json& b, double tol) {
        if (a.is_null() && b.is_null()) return;
        if (a.is_null() || b.is_null()) {
            out.push_back({name, where, stat, a.is_null() ? "-" : a.dump(),
                           b.is_null() ? "-" : b.dump(), "", true});
            return;
        }
        const double x = a.get<double>(), y = b.get<double>();
        const double r = rel(y, x);
        if (r > tol || (x != y && tol == 0))
            out.push_back({name, where, stat, a.dump(), b.dump(),
                           fmt::format("{:+.3f}%", x ? 100.0 * (y - x) / x : 100.0), true});
        else if (x != y)
            out.push_back(
                {name, where, stat, a.dump(), b.dump(),
                 fmt::format("{:+.3f}% (within {:g}%)", x ? 100.0 * (y - x) / x : 0.0, 100 * tol),
                 false});
    };
    const auto& fa = old.at("frames");
    const auto& fb = now.at("frames");
    if (fa.size() != fb.size())
        out.push_back({name, "run", "frames", std::to_string(fa.size()), std::to_string(fb.size()),
                       "", true});
    for (size_t i = 0; i < std::min(fa.size(), fb.size()); ++i) {
        const std::string w = fmt::format("frame {}", i);
        const auto& a = fa[i];
        const auto& b = fb[i];
        if (a.at("image") != b.at("image"))
            out.push_back({name, w, "image", a.at("image"), b.at("image"), "pixels changed", true});
        if (a.at("mesa") != b.at("mesa"))
            out.push_back(
                {name, w, "mesa", a.at("mesa"), b.at("mesa"), "", b.at("mesa") != "match"});
        num(w, "cycles", a.value("cycles", ordered_json()), b.value("cycles", ordered_json()),
            m.tolerance.at("cycles"));
        num(w, "dram_bytes", a.value("dram_bytes", ordered_json()),
            b.value("dram_bytes", ordered_json()), m.tolerance.at("dram_bytes"));
    }
    std::vector<std::string> blocks;
    for (const auto& [k, v] : old.at("busy").items()) blocks.push_back(k);
    for (const auto& [k, v] : now.at("busy").items())
        if (!old.at("busy").contains(k)) blocks.push_back(k);
    for (const auto& b : blocks)
        num("run", "busy." + b, old.at("busy").value(b, ordered_json()),
            now.at("busy").value(b, ordered_json()), m.tolerance.at("busy"));
}

}  // namespace

Runner add_regress(CLI::App& app) {
    auto* cmd = app.add_subcommand(
        "regress", "Run a regression manifest and compare frames and statistics with its goldens");
    struct Opts {
        std::string manifest = "tests/regress/suite.yaml", out = "regress-out";
        std::vector<std::string> sets;
        bool update = false, quiet = false;
        unsigned jobs = 0;
    };
    auto o = std::make_shared<Opts>();
    cmd->add_option("manifest", o->manifest,
                    "regression manifest (YAML); default tests/regress/suite.yaml");
    cmd->add_flag("--update", o->update,
                  "rewrite the goldens with this run's results, and say what changed");
    cmd->add_option("--set", o->sets, "override a parameter in every run, key=value (repeatable)")
        ->allow_extra_args(false);
    cmd->add_option("-o,--out", o->out, "folder for the runs");
    cmd->add_option("-j,--jobs", o->jobs, "runs at once (default: the number of CPUs)");
    cmd->add_flag("-q,--quiet", o->quiet, "no progress line");
    return [o] {
        const Manifest m = load_manifest(o->manifest, o->sets);
        std::vector<sweep::Job> jobs;
        for (const auto& r : m.runs) {
            sweep::Job j;
            j.trace = r.trace;
            j.args = r.args;
            std::string safe = r.name;
            for (char& c : safe)
                if (!std::isalnum(static_cast<unsigned char>(c)) && c != '-' && c != '_' &&
                    c != '.')
                    c = '_';
            j.dir = (fs::path(o->out) / safe).string();
            j.key = r.name;
            jobs.push_back(std::move(j));
        }
        std::vector<const sweep::Job*> todo;
        for (const auto& j : jobs) todo.push_back(&j);
        std::map<std::string, std::string> errors;
        run_jobs(todo, o->jobs ? o->jobs : default_jobs(), o->quiet, "regress",
                 [&](const sweep::Job& j, int code, const std::string& err, double) {
                     if (code != 0) errors[j.key] = err;
                 });
        ordered_json golden = ordered_json::object();
        const bool have_golden = fs::exists(m.golden);
        if (have_golden) {
            try {
                golden = ordered_json::parse(slurp(m.golden)).at("runs");
            } catch (const nlohmann::json::exception& e) {
                fail("{}: not a golden file: {}", m.golden.string(), e.what());
            }
        }
        ordered_json now = ordered_json::object();
        std::vector<Change> changes;
        for (size_t i = 0; i < m.runs.size(); ++i) {
            const Run& r = m.runs[i];
            if (errors.count(r.name)) {
                changes.push_back(
                    {r.name, "run", "status", "ok", "failed", errors[r.name].substr(0, 200), true});
                if (golden.contains(r.name)) now[r.name] = golden[r.name];
                continue;
            }
            now[r.name] = result_of(r, jobs[i].dir);
            if (!golden.contains(r.name))
                changes.push_back({r.name, "run", "golden", "-", "new", "", !o->update});
            else
                compare(r.name, golden[r.name], now[r.name], m, changes);
        }
        for (const auto& [k, v] : golden.items())
            if (!now.contains(k))
                changes.push_back({k, "run", "golden", "present", "removed", "", !o->update});
        size_t regressions = 0;
        for (const auto& c : changes) regressions += c.regression;
        if (!changes.empty()) {
            fmt::print("{:<44} {:<9} {:<22} {:>18} {:>18}  {}\n", "run", "where", "statistic",
                       "golden", "now", "change");
            for (const auto& c : changes)
                fmt::print("{:<44} {:<9} {:<22} {:>18} {:>18}  {}{}\n", c.run.substr(0, 44),
                           c.where, c.stat, c.before, c.after, c.delta,
                           c.regression && !o->update ? "  REGRESSION" : "");
        }
        if (o->update) {
            ordered_json out;
            out["manifest"] = fs::path(o->manifest).filename().string();
            out["tolerance"] = m.tolerance;
            out["runs"] = now;
            std::ofstream(m.golden) << out.dump(1) << "\n";
            fmt::print("{}: {} runs; {} changes written to {}\n", o->manifest, m.runs.size(),
                       changes.size(), m.golden.string());
            return errors.empty() ? 0 : 1;
        }
        if (!have_golden)
            fail("{}: no goldens at {}; run with --update to write them", o->manifest,
                 m.golden.string());
        fmt::print("{}: {} runs, {} regressions{}\n", o->manifest, m.runs.size(), regressions,
                   changes.size() > regressions
                       ? fmt::format(", {} changes within tolerance", changes.size() - regressions)
                       : "");
        return regressions ? 1 : 0;
    };
}

}  // namespace gpusim::app
