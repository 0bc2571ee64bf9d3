#pragma once

// A set of calls, as glretrace's --snapshot takes one: comma-separated call
// numbers and ranges ("361,391-421") and the words `frame` (every present),
// `draw` (every draw or clear) and `readpixels` (every glReadPixels).

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace gpusim::trace {

class CallSet {
  public:
    CallSet() = default;
    // Error naming `what` (the option) and the part that is not a call,
    // range or word.
    CallSet(const std::string& text, const std::string& what);

    bool empty() const { return ranges_.empty() && !frames_ && !draws_ && !readpixels_; }
    // Whether call `no`, named `name`, is in the set.
    bool contains(uint64_t no, const std::string& name) const;

    static bool is_present(const std::string& name);
    static bool is_draw(const std::string& name);
    static bool is_readpixels(const std::string& name);

  private:
    std::vector<std::pair<uint64_t, uint64_t>> ranges_;  // inclusive
    bool frames_ = false, draws_ = false, readpixels_ = false;
};

}  // namespace gpusim::trace
