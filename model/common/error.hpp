#pragma once

#include <fmt/format.h>

#include <stdexcept>
#include <string>

namespace gpusim {

// Every user-facing failure (bad trace, bad config, unsupported call, shader
// error) is reported with this type. The message names the file, call or line
// and what was expected; main() prints it and exits non-zero.
class Error : public std::runtime_error {
  public:
    explicit Error(const std::string& what) : std::runtime_error(what) {}
};

template <typename... Args>
[[noreturn]] void fail(fmt::format_string<Args...> format, Args&&... args) {
    throw Error(fmt::format(format, std::forward<Args>(args)...));
}

}  // namespace gpusim
