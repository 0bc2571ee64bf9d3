#include "gpu/common/topology.hpp"

#include <fmt/format.h>

#include <algorithm>

namespace gpusim::gpu {

void Topology::block(const std::string& name, const std::string& what) {
    blocks_.emplace_back(name, what);
}

void Topology::edge(const std::string& from, const std::string& to, const std::string& what) {
    edges_.push_back({from, to, what});
}

void Topology::omitted(const std::string& name, const std::string& why) {
    omitted_.emplace_back(name, why);
}

bool Topology::has(const std::string& name) const {
    return std::any_of(blocks_.begin(), blocks_.end(),
                       [&](const auto& b) { return b.first == name; });
}

std::string Topology::print() const {
    size_t w = 0;
    for (const auto& [n, what] : blocks_) w = std::max(w, n.size());
    std::string s = "blocks:\n";
    for (const auto& [n, what] : blocks_) s += fmt::format("  {:<{}}  {}\n", n, w, what);
    size_t ew = 0;
    for (const Edge& e : edges_) ew = std::max(ew, e.from.size() + e.to.size() + 4);
    s += "connections:\n";
    for (const Edge& e : edges_)
        s += fmt::format("  {:<{}}  {}\n", e.from + " -> " + e.to, ew, e.what);
    if (!omitted_.empty()) {
        s += "not built:\n";
        for (const auto& [n, why] : omitted_) s += fmt::format("  {}: {}\n", n, why);
    }
    return s;
}

}  // namespace gpusim::gpu
