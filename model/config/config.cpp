#include "config/config.hpp"

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <functional>

#include "common/error.hpp"

namespace gpusim::config {

namespace {

struct Setter {
    ParamInfo info;
    std::function<void(GpuConfig&, const std::string&, const std::string&)> set;
    std::function<std::string(const GpuConfig&)> get;
};

std::string trim(std::string s) {
    while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) s.pop_back();
    size_t i = 0;
    while (i < s.size() && std::isspace(static_cast<unsigned char>(s[i]))) ++i;
    return s.substr(i);
}

[[noreturn]] void bad_value(const std::string& where, const ParamInfo& p, const std::string& v, const std::string& expected) {
    fail("{}: '{}' must be {}{}, not '{}'", where, p.key, expected, p.unit.empty() ? "" : fmt::format(" ({})", p.unit), v);
}

int64_t parse_int(const std::string& where, const ParamInfo& p, const std::string& v) {
    size_t used = 0;
    int64_t x = 0;
    try {
        x = std::stoll(v, &used);
    } catch (...) {
        used = 0;
    }
    if (used == 0 || used != v.size()) bad_value(where, p, v, "an integer");
    if (double(x) < p.min || double(x) > p.max)
        bad_value(where, p, v, fmt::format("an integer from {} to {}", int64_t(p.min), int64_t(p.max)));
    return x;
}

double parse_real(const std::string& where, const ParamInfo& p, const std::string& v) {
    size_t used = 0;
    double x = 0;
    try {
        x = std::stod(v, &used);
    } catch (...) {
        used = 0;
    }
    if (used == 0 || used != v.size() || !std::isfinite(x)) bad_value(where, p, v, "a number");
    if (x < p.min || x > p.max) bad_value(where, p, v, fmt::format("a number from {} to {}", p.min, p.max));
    return x;
}

bool parse_flag(const std::string& where, const ParamInfo& p, const std::string& v) {
    if (v == "true" || v == "1" || v == "yes" || v == "on") return true;
    if (v == "false" || v == "0" || v == "no" || v == "off") return false;
    bad_value(where, p, v, "true or false");
}

#define GPUSIM_PARSE_int(where, p, v) parse_int(where, p, v)
#define GPUSIM_PARSE_real(where, p, v) parse_real(where, p, v)
#define GPUSIM_PARSE_flag(where, p, v) parse_flag(where, p, v)
#define GPUSIM_PARSE_text(where, p, v) (v)
#define GPUSIM_SHOW_int(x) std::to_string(x)
#define GPUSIM_SHOW_real(x) fmt::format("{}", x)
#define GPUSIM_SHOW_flag(x) std::string((x) ? "true" : "false")
#define GPUSIM_SHOW_text(x) (x)

const std::vector<Setter>& setters() {
    static const std::vector<Setter> table = [] {
        std::vector<Setter> t;
        const GpuConfig d;
#define GPUSIM_SETTER(f, key, type, def, unit, lo, hi, desc)                                             \
    t.push_back(Setter{ParamInfo{key, #type, unit, desc, GPUSIM_SHOW_##type(d.f), double(lo), double(hi)}, \
                       [](GpuConfig& c, const std::string& where, const std::string& v) {               \
                           ParamInfo p{key, #type, unit, desc, "", double(lo), double(hi)};             \
                           c.f = GPUSIM_PARSE_##type(where, p, v);                                      \
                       },                                                                               \
                       [](const GpuConfig& c) { return GPUSIM_SHOW_##type(c.f); }});
        GPUSIM_CONFIG_PARAMS(GPUSIM_SETTER)
#undef GPUSIM_SETTER
        return t;
    }();
    return table;
}

const Setter& find(const std::string& key, const std::string& where) {
    for (const auto& s : setters())
        if (s.info.key == key) return s;
    fail("{}: unknown parameter '{}' (gpusim config --list shows every parameter)", where, key);
}

void check(const GpuConfig& c, const std::string& where) {
    if (c.warp_width % 4) fail("{}: 'gpu.warp_width' must be a multiple of 4, not {}", where, c.warp_width);
    auto pow2 = [](int64_t v) { return v > 0 && (v & (v - 1)) == 0; };
    if (!pow2(c.tile_width) || !pow2(c.tile_height))
        fail("{}: 'mem.tile_width' and 'mem.tile_height' must be powers of two, not {}x{}", where, c.tile_width, c.tile_height);
    if (c.scheduler != "gto" && c.scheduler != "lrr")
        fail("{}: 'gpu.scheduler' must be gto or lrr, not '{}'", where, c.scheduler);
    if (c.l2_replacement != "lru" && c.l2_replacement != "fifo")
        fail("{}: 'l2.replacement' must be lru or fifo, not '{}'", where, c.l2_replacement);
    if (!pow2(c.l2_line) || !pow2(c.tex_l1_line)) fail("{}: cache line sizes must be powers of two", where);
    if (c.tex_l1_line != c.l2_line)
        fail("{}: 'tex.l1.line_bytes' ({}) must equal 'l2.line_bytes' ({})", where, c.tex_l1_line, c.l2_line);
}

void walk(GpuConfig& c, const YAML::Node& n, const std::string& prefix, const std::string& what) {
    if (n.IsMap()) {
        for (const auto& kv : n) {
            const std::string k = kv.first.as<std::string>();
            walk(c, kv.second, prefix.empty() ? k : prefix + "." + k, what);
        }
        return;
    }
    const std::string where = fmt::format("{} line {}", what, n.Mark().line + 1);
    if (!n.IsScalar()) fail("{}: '{}' must be a single value", where, prefix);
    find(prefix, where).set(c, where, n.as<std::string>());
}

}  // namespace

const std::vector<ParamInfo>& parameters() {
    static const std::vector<ParamInfo> list = [] {
        std::vector<ParamInfo> v;
        for (const auto& s : setters()) v.push_back(s.info);
        return v;
    }();
    return list;
}

GpuConfig defaults() { return GpuConfig{}; }

void load_text(GpuConfig& c, const std::string& text, const std::string& what) {
    YAML::Node root;
    try {
        root = YAML::Load(text);
    } catch (const YAML::Exception& e) {
        fail("{} line {}: not valid YAML: {}", what, e.mark.line + 1, e.msg);
    }
    if (root.IsNull()) return;
    if (!root.IsMap()) fail("{}: a config is a map of parameters", what);
    walk(c, root, "", what);
    check(c, what);
}

void load_file(GpuConfig& c, const std::string& path) {
    YAML::Node root;
    try {
        root = YAML::LoadFile(path);
    } catch (const YAML::BadFile&) {
        fail("{}: cannot open the config file", path);
    } catch (const YAML::Exception& e) {
        fail("{} line {}: not valid YAML: {}", path, e.mark.line + 1, e.msg);
    }
    if (root.IsNull()) return;
    if (!root.IsMap()) fail("{}: a config is a map of parameters", path);
    walk(c, root, "", path);
    check(c, path);
}

void set(GpuConfig& c, const std::string& a) {
    const size_t eq = a.find('=');
    const std::string where = fmt::format("--set {}", a);
    if (eq == std::string::npos) fail("{}: expected key=value", where);
    find(trim(a.substr(0, eq)), where).set(c, where, trim(a.substr(eq + 1)));
    check(c, where);
}

std::map<std::string, std::string> values(const GpuConfig& c) {
    std::map<std::string, std::string> out;
    for (const auto& s : setters()) out[s.info.key] = s.get(c);
    return out;
}

}  // namespace gpusim::config
