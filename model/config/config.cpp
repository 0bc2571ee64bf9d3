#include "config/config.hpp"

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>

#include "common/error.hpp"
#include "config/gpu_params.hpp"

namespace gpusim::config {

const std::map<std::string, std::string>& embedded_configs();  // generated from configs/

namespace {

void apply_dram_preset(GpuConfig& c, const std::string& name, const std::string& where);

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

[[noreturn]] void bad_value(const std::string& where, const ParamInfo& p, const std::string& v,
                            const std::string& expected) {
    fail("{}: '{}' must be {}{}, not '{}'", where, p.key, expected,
         p.unit.empty() ? "" : fmt::format(" ({})", p.unit), v);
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
        bad_value(where, p, v,
                  fmt::format("an integer from {} to {}", int64_t(p.min), int64_t(p.max)));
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
    if (x < p.min || x > p.max)
        bad_value(where, p, v, fmt::format("a number from {} to {}", p.min, p.max));
    return x;
}

bool parse_flag(const std::string& where, const ParamInfo& p, const std::string& v) {
    if (v == "true" || v == "1" || v == "yes" || v == "on") return true;
    if (v == "false" || v == "0" || v == "no" || v == "off") return false;
    bad_value(where, p, v, "true or false");
}

template <typename E>
E parse_choice(const std::string& where, const ParamInfo& p, const std::string& v) {
    const auto& names = choice_names<E>();
    for (size_t i = 0; i < names.size(); ++i)
        if (names[i] == v) return E(i);
    fail("{}: '{}' must be {}, not '{}'", where, p.key, choice_list(names), v);
}

// A value of the field's type from its text, and back.
template <typename T>
T parse(const std::string& where, const ParamInfo& p, const std::string& v) {
    if constexpr (std::is_same_v<T, int64_t>)
        return parse_int(where, p, v);
    else if constexpr (std::is_same_v<T, double>)
        return parse_real(where, p, v);
    else if constexpr (std::is_same_v<T, bool>)
        return parse_flag(where, p, v);
    else if constexpr (std::is_same_v<T, std::string>)
        return v;
    else
        return parse_choice<T>(where, p, v);
}

template <typename T>
std::string show(const T& x) {
    if constexpr (std::is_same_v<T, int64_t>)
        return std::to_string(x);
    else if constexpr (std::is_same_v<T, double>)
        return fmt::format("{}", x);
    else if constexpr (std::is_same_v<T, bool>)
        return x ? "true" : "false";
    else if constexpr (std::is_same_v<T, std::string>)
        return x;
    else
        return choice_name(x);
}

const std::vector<Setter>& setters() {
    static const std::vector<Setter> table = [] {
        std::vector<Setter> t;
        const GpuConfig d;
#define GPUSIM_SETTER(f, key, type, def, unit, lo, hi, desc)                                 \
    t.push_back(Setter{ParamInfo{key, #type, unit, desc, show(d.f), double(lo), double(hi)}, \
                       [](GpuConfig& c, const std::string& where, const std::string& v) {    \
                           ParamInfo p{key, #type, unit, desc, "", double(lo), double(hi)};  \
                           c.f = parse<decltype(c.f)>(where, p, v);                          \
                       },                                                                    \
                       [](const GpuConfig& c) { return show(c.f); }});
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
    if (c.warp_width % 4)
        fail("{}: 'gpu.warp_width' must be a multiple of 4, not {}", where, c.warp_width);
    auto pow2 = [](int64_t v) { return v > 0 && (v & (v - 1)) == 0; };
    if (!pow2(c.tile_width) || !pow2(c.tile_height))
        fail("{}: 'mem.tile_width' and 'mem.tile_height' must be powers of two, not {}x{}", where,
             c.tile_width, c.tile_height);
    if (!pow2(c.l2_line) || !pow2(c.tex_l1_line))
        fail("{}: cache line sizes must be powers of two", where);
    try {
        (void)dram_params(c);
    } catch (const Error& e) {
        std::string m = e.what();
        if (m.rfind("config: ", 0) == 0) m = m.substr(8);
        fail("{}: {}", where, m);
    }
    if (c.tex_l1_line != c.l2_line)
        fail("{}: 'tex.l1.line_bytes' ({}) must equal 'l2.line_bytes' ({})", where, c.tex_l1_line,
             c.l2_line);
}

struct Entry {
    std::string key, value, where;
};

void collect(const YAML::Node& n, const std::string& prefix, const std::string& what,
             std::vector<Entry>& out) {
    if (n.IsMap()) {
        for (const auto& kv : n) {
            const std::string k = kv.first.as<std::string>();
            collect(kv.second, prefix.empty() ? k : prefix + "." + k, what, out);
        }
        return;
    }
    const std::string where = fmt::format("{} line {}", what, n.Mark().line + 1);
    if (!n.IsScalar()) fail("{}: '{}' must be a single value", where, prefix);
    out.push_back({prefix, n.as<std::string>(), where});
}

void apply_entries(GpuConfig& c, const YAML::Node& root, const std::string& what) {
    std::vector<Entry> entries;
    collect(root, "", what, entries);
    // The DRAM preset first, so that the file's own dram.* keys override it.
    for (const Entry& e : entries)
        if (e.key == "dram.preset") apply_dram_preset(c, e.value, e.where);
    for (const Entry& e : entries)
        if (e.key != "dram.preset") find(e.key, e.where).set(c, e.where, e.value);
}

YAML::Node parse_yaml(const std::string& text, const std::string& what) {
    try {
        return YAML::Load(text);
    } catch (const YAML::Exception& e) {
        fail("{} line {}: not valid YAML: {}", what, e.mark.line + 1, e.msg);
    }
}

void apply_dram_preset(GpuConfig& c, const std::string& name, const std::string& where) {
    const auto& m = embedded_configs();
    auto it = m.find("dram/" + name);
    if (it == m.end()) {
        std::string names;
        for (const auto& [k, text] : m)
            if (k.rfind("dram/", 0) == 0) names += (names.empty() ? "" : ", ") + k.substr(5);
        fail("{}: 'dram.preset' must be one of {}, not '{}'", where, names, name);
    }
    const std::string what = "configs/dram/" + name + ".yaml";
    const YAML::Node root = parse_yaml(it->second, what);
    std::vector<Entry> entries;
    collect(root, "", what, entries);
    for (const Entry& e : entries) {
        if (e.key.rfind("dram.", 0) != 0 || e.key == "dram.preset")
            fail("{}: a DRAM preset sets only dram.* keys, not '{}'", e.where, e.key);
        find(e.key, e.where).set(c, e.where, e.value);
    }
    c.dram_preset = name;
}

}  // namespace

std::vector<std::string> choice_names_of(std::string_view enumerators) {
    std::vector<std::string> out(1);
    for (char ch : enumerators) {
        if (ch == ',') {
            out.emplace_back();
        } else if (!std::isspace(static_cast<unsigned char>(ch))) {
            out.back() += char(std::tolower(static_cast<unsigned char>(ch)));
        }
    }
    return out;
}

std::string choice_list(const std::vector<std::string>& names) {
    std::string s;
    for (size_t i = 0; i < names.size(); ++i)
        s += (i == 0 ? "" : i + 1 == names.size() ? " or " : ", ") + names[i];
    return s;
}

const std::vector<ParamInfo>& parameters() {
    static const std::vector<ParamInfo> list = [] {
        std::vector<ParamInfo> v;
        for (const auto& s : setters()) v.push_back(s.info);
        return v;
    }();
    return list;
}

GpuConfig defaults() {
    return GpuConfig{};
}

void load_text(GpuConfig& c, const std::string& text, const std::string& what) {
    const YAML::Node root = parse_yaml(text, what);
    if (root.IsNull()) return;
    if (!root.IsMap()) fail("{}: a config is a map of parameters", what);
    apply_entries(c, root, what);
    check(c, what);
}

void load_file(GpuConfig& c, const std::string& path) {
    std::ifstream in(path);
    if (!in) fail("{}: cannot open the config file", path);
    std::stringstream ss;
    ss << in.rdbuf();
    load_text(c, ss.str(), path);
}

std::vector<std::string> config_names() {
    std::vector<std::string> v;
    for (const auto& [k, text] : embedded_configs()) v.push_back(k);
    return v;
}

void load(GpuConfig& c, const std::string& name_or_path) {
    if (std::filesystem::is_regular_file(name_or_path)) return load_file(c, name_or_path);
    const auto& m = embedded_configs();
    if (auto it = m.find(name_or_path); it != m.end())
        return load_text(c, it->second, "config '" + name_or_path + "'");
    std::string names;
    for (const auto& [k, text] : m) names += (names.empty() ? "" : ", ") + k;
    fail("{}: no such config file, and not a built-in config ({})", name_or_path, names);
}

std::string dump(const GpuConfig& c) {
    std::string out;
    for (const auto& s : setters()) {
        const std::string v = s.get(c);
        const bool quote = s.info.type == "text" || s.info.type == "choice";
        out += fmt::format("{}: {}\n", s.info.key, quote ? "\"" + v + "\"" : v);
    }
    return out;
}

void set(GpuConfig& c, const std::string& a) {
    const size_t eq = a.find('=');
    const std::string where = fmt::format("--set {}", a);
    if (eq == std::string::npos) fail("{}: expected key=value", where);
    const std::string key = trim(a.substr(0, eq)), value = trim(a.substr(eq + 1));
    if (key == "dram.preset")
        apply_dram_preset(c, value, where);
    else
        find(key, where).set(c, where, value);
    check(c, where);
}

std::map<std::string, std::string> values(const GpuConfig& c) {
    std::map<std::string, std::string> out;
    for (const auto& s : setters()) out[s.info.key] = s.get(c);
    return out;
}

}  // namespace gpusim::config
