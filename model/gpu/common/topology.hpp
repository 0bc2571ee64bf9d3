#pragma once

// The blocks a GPU was built from and how they connect, recorded by the
// builder as it binds each port (so it cannot disagree with what runs), for
// `gpusim run --topology`. Plain C++.

#include <string>
#include <vector>

namespace gpusim::gpu {

class Topology {
  public:
    void block(const std::string& name, const std::string& what);
    void edge(const std::string& from, const std::string& to, const std::string& what);
    // A block the trace did not need, and why it was left out.
    void omitted(const std::string& name, const std::string& why);
    bool has(const std::string& name) const;
    std::string print() const;

    struct Edge {
        std::string from, to, what;
    };
    const std::vector<Edge>& edges() const { return edges_; }

  private:
    std::vector<std::pair<std::string, std::string>> blocks_, omitted_;
    std::vector<Edge> edges_;
};

}  // namespace gpusim::gpu
