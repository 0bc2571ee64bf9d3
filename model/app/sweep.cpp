#include "app/sweep.hpp"

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "common/error.hpp"
#include "config/config.hpp"

namespace fs = std::filesystem;
using nlohmann::ordered_json;

namespace gpusim::app::sweep {

uint64_t fnv1a(const void* data, size_t n, uint64_t h) {
    const auto* p = static_cast<const unsigned char*>(data);
    for (size_t i = 0; i < n; ++i) {
        h ^= p[i];
        h *= 0x100000001b3ull;
    }
    return h;
}

uint64_t hash_file(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) fail("{}: cannot read", path);
    std::vector<char> buf(1 << 20);
    uint64_t h = 0xcbf29ce484222325ull;
    while (in) {
        in.read(buf.data(), std::streamsize(buf.size()));
        h = fnv1a(buf.data(), size_t(in.gcount()), h);
    }
    return h;
}

std::string hex64(uint64_t v) {
    return fmt::format("{:016x}", v);
}

namespace {

std::string where(const Spec& s, const YAML::Node& n) {
    return fmt::format("{} line {}", s.path, n.Mark().line + 1);
}

std::vector<std::string> strings(const Spec& s, const YAML::Node& n, const std::string& key) {
    std::vector<std::string> out;
    if (n.IsScalar()) {
        out.push_back(n.as<std::string>());
    } else if (n.IsSequence()) {
        for (const auto& v : n) {
            if (!v.IsScalar()) fail("{}: '{}' must list plain values", where(s, v), key);
            out.push_back(v.as<std::string>());
        }
    } else {
        fail("{}: '{}' must be a value or a list of values", where(s, n), key);
    }
    if (out.empty()) fail("{}: '{}' is empty", where(s, n), key);
    return out;
}

}  // namespace

std::string slurp(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    std::ostringstream ss;
    ss << in.rdbuf();
    return ss.str();
}

YAML::Node load_yaml(const std::string& path, const std::string& what) {
    try {
        return YAML::LoadFile(path);
    } catch (const YAML::BadFile&) {
        fail("{}: cannot read the {}", path, what);
    } catch (const YAML::ParserException& e) {
        fail("{} line {}: not valid YAML: {}", path, e.mark.line + 1, e.msg);
    }
}

static Spec read_spec(const std::string& path) {
    Spec s;
    s.path = path;
    const YAML::Node root = load_yaml(path, "sweep spec");
    if (!root.IsMap()) fail("{}: a sweep spec is a mapping with 'traces' and 'grid'", path);
    for (const auto& kv : root) {
        const std::string key = kv.first.as<std::string>();
        const YAML::Node& v = kv.second;
        if (key == "traces") {
            s.traces = strings(s, v, key);
        } else if (key == "grid") {
            if (!v.IsMap()) fail("{}: 'grid' must map parameters to lists of values", where(s, v));
            for (const auto& g : v)
                s.grid.emplace_back(g.first.as<std::string>(),
                                    strings(s, g.second, g.first.as<std::string>()));
        } else if (key == "config") {
            s.config = v.as<std::string>();
        } else if (key == "set") {
            s.sets = strings(s, v, key);
        } else if (key == "fidelity") {
            s.fidelity = v.as<std::string>();
        } else if (key == "frames") {
            s.frames = v.as<std::string>();
        } else {
            fail("{}: unknown key '{}' (expected traces, grid, config, set, fidelity or frames)",
                 where(s, kv.first), key);
        }
    }
    if (s.traces.empty()) fail("{}: no 'traces'", path);
    return s;
}

Spec load_spec(const std::string& path) {
    try {
        return read_spec(path);
    } catch (const YAML::Exception& e) {
        // A value of the wrong kind (a list where a name belongs, ...).
        fail("{} line {}: {}", path, e.mark.line + 1, e.msg);
    }
}

std::vector<Job> expand(const Spec& spec, const std::string& out, const std::string& version) {
    // The grid's points in odometer order.
    std::vector<std::vector<std::pair<std::string, std::string>>> points(1);
    for (const auto& [key, values] : spec.grid) {
        std::vector<std::vector<std::pair<std::string, std::string>>> next;
        for (const auto& p : points)
            for (const auto& v : values) {
                auto q = p;
                q.emplace_back(key, v);
                next.push_back(std::move(q));
            }
        points = std::move(next);
    }
    std::vector<Job> jobs;
    for (const auto& t : spec.traces) {
        if (!fs::exists(t)) fail("{}: trace '{}' does not exist", spec.path, t);
        const std::string trace = fs::absolute(t).lexically_normal().string();
        const std::string trace_hash = hex64(hash_file(trace));
        for (const auto& point : points) {
            config::GpuConfig c = config::defaults();
            std::vector<std::string> sets = spec.sets;
            for (const auto& [k, v] : point) sets.push_back(k + "=" + v);
            try {
                if (!spec.config.empty()) config::load(c, spec.config);
                for (const auto& a : sets) config::set(c, a);
                config::set(c, "sim.fidelity=" + spec.fidelity);
            } catch (const Error& e) {
                fail("{}: {}", spec.path, e.what());
            }
            std::string canon = version + "\n" + trace_hash + "\n" + spec.frames + "\n";
            for (const auto& [k, v] : config::values(c)) canon += k + "=" + v + "\n";
            Job j;
            j.trace = trace;
            j.point = point;
            j.key = hex64(fnv1a(canon.data(), canon.size()));
            j.dir = (fs::path(out) / "jobs" / (fs::path(t).stem().string() + "-" + j.key)).string();
            if (!spec.config.empty()) {
                const std::string cfg =
                    fs::exists(spec.config) ? fs::absolute(spec.config).string() : spec.config;
                j.args.insert(j.args.end(), {"--config", cfg});
            }
            for (const auto& a : sets) j.args.insert(j.args.end(), {"--set", a});
            j.args.insert(j.args.end(), {"--fidelity", spec.fidelity});
            if (!spec.frames.empty()) j.args.insert(j.args.end(), {"--frames", spec.frames});
            jobs.push_back(std::move(j));
        }
    }
    return jobs;
}

std::string job_status(const Job& job) {
    const fs::path d(job.dir);
    if (!fs::exists(d / "job.json")) return "pending";
    try {
        const auto j = nlohmann::json::parse(slurp((d / "job.json").string()));
        if (j.value("key", "") != job.key) return "pending";
        if (j.value("status", "") == "ok" && fs::exists(d / "report.json")) return "ok";
        return "failed";
    } catch (const nlohmann::json::exception&) {
        return "pending";
    }
}

void record(const Job& job, int exit_code, const std::string& error, double host_seconds) {
    ordered_json j;
    j["key"] = job.key;
    j["trace"] = job.trace;
    ordered_json p = ordered_json::object();
    for (const auto& [k, v] : job.point) p[k] = v;
    j["point"] = p;
    j["args"] = job.args;
    j["status"] = exit_code == 0 ? "ok" : "failed";
    j["exit_code"] = exit_code;
    j["error"] = error;
    j["host_seconds"] = host_seconds;
    fs::create_directories(job.dir);
    std::ofstream((fs::path(job.dir) / "job.json").string()) << j.dump(1) << "\n";
}

namespace {

uint64_t dram_total(const nlohmann::json& bw) {
    uint64_t n = 0;
    for (const auto& [c, v] : bw.at("dram_bytes").items())
        n += v.value("read", uint64_t(0)) + v.value("write", uint64_t(0));
    return n;
}

}  // namespace

ordered_json result_row(const Job& job) {
    ordered_json r;
    r["trace"] = fs::path(job.trace).stem().string();
    for (const auto& [k, v] : job.point) r[k] = v;
    r["key"] = job.key;
    const std::string status = job_status(job);
    r["status"] = status;
    r["error"] = "";
    if (status != "ok") {
        if (status == "failed") {
            const auto j = nlohmann::json::parse(slurp((fs::path(job.dir) / "job.json").string()));
            r["error"] = j.value("error", "");
        }
        return r;
    }
    const auto rep = nlohmann::json::parse(slurp((fs::path(job.dir) / "report.json").string()));
    const auto host = nlohmann::json::parse(slurp((fs::path(job.dir) / "host.json").string()));
    const auto& frames = rep.at("frames");
    r["frames"] = frames.size();
    const auto& t = rep.at("timing");
    if (!t.is_null()) {
        double cycles = 0, ns = 0;
        for (const auto& f : frames) {
            cycles += f.at("timing").at("core_cycles").get<double>();
            ns += f.at("timing").at("time_ns").get<double>();
        }
        const double n = frames.empty() ? 1.0 : double(frames.size());
        r["cycles_per_frame"] = cycles / n;
        r["frame_time_us"] = ns / n / 1000.0;
        r["bottleneck"] = t.at("bottleneck");
        for (const auto& [b, v] : t.at("blocks").items()) r["util." + b] = v.at("utilisation");
        const auto& bw = t.at("bandwidth");
        for (const char* level : {"l1_bytes", "l2_bytes"})
            for (const auto& [c, v] : bw.at(level).items())
                r[fmt::format("bytes.{}.{}", std::string(level).substr(0, 2), c)] = v;
        for (const auto& [c, v] : bw.at("dram_bytes").items()) {
            r["bytes.dram_read." + c] = v.value("read", uint64_t(0));
            r["bytes.dram_write." + c] = v.value("write", uint64_t(0));
        }
        r["dram_bytes"] = dram_total(bw);
        for (const auto& [c, v] : bw.at("hit_rates").items()) r["hit." + c] = v;
        r["dram_gbps"] = bw.at("dram_achieved_gbps");
        r["dram_peak_gbps"] = bw.at("dram_peak_gbps");
        const double peak = bw.at("dram_peak_gbps").get<double>();
        r["dram_fraction_of_peak"] =
            peak > 0 ? bw.at("dram_achieved_gbps").get<double>() / peak : 0.0;
    }
    // The config figures a cost proxy needs.
    const auto& cfg = rep.at("config");
    const auto num = [&](const char* k) {
        return cfg.contains(k) ? std::stod(cfg.at(k).get<std::string>()) : 0.0;
    };
    const double cores = num("gpu.cores");
    r["cfg.cores"] = cores;
    r["cfg.core_clock_mhz"] = num("gpu.core_clock_mhz");
    r["cfg.cache_kb"] = num("l2.size_kb") + cores * num("tex.l1.size_kb") +
                        num("vertex.l1.size_kb") + num("rop.color_cache_kb") +
                        num("rop.depth_cache_kb");
    r["host_seconds"] = host.at("wall_seconds");
    return r;
}

std::vector<ordered_json> collect(const std::vector<Job>& jobs, const std::string& out) {
    std::vector<ordered_json> rows;
    std::vector<std::string> columns;
    for (const auto& j : jobs) {
        rows.push_back(result_row(j));
        for (const auto& [k, v] : rows.back().items())
            if (std::find(columns.begin(), columns.end(), k) == columns.end()) columns.push_back(k);
    }
    fs::create_directories(out);
    std::ofstream((fs::path(out) / "results.json").string()) << ordered_json(rows).dump(1) << "\n";
    std::ofstream csv((fs::path(out) / "results.csv").string());
    auto cell = [](const ordered_json& v) {
        std::string s = v.is_string() ? v.get<std::string>() : v.is_null() ? "" : v.dump();
        if (s.find_first_of(",\"\n") != std::string::npos) {
            std::string q = "\"";
            for (char c : s)
                q += c == '"' ? std::string("\"\"") : std::string(1, c == '\n' ? ' ' : c);
            return q + "\"";
        }
        return s;
    };
    for (size_t i = 0; i < columns.size(); ++i) csv << (i ? "," : "") << columns[i];
    csv << "\n";
    for (const auto& r : rows) {
        for (size_t i = 0; i < columns.size(); ++i)
            csv << (i ? "," : "") << (r.contains(columns[i]) ? cell(r[columns[i]]) : "");
        csv << "\n";
    }
    return rows;
}

}  // namespace gpusim::app::sweep
