#include "gpu/common/stats.hpp"

#include <cctype>
#include <stdexcept>

namespace gpusim::gpu {

Counter Stats::add(const std::string& name, const std::string& unit,
                   const std::string& description) {
    for (const Info& i : info_)
        if (i.name == name) throw std::logic_error("statistic " + name + " declared twice");
    info_.push_back({name, unit, description});
    values_.push_back(0);
    Counter c;
    c.v_ = &values_.back();
    c.index_ = uint32_t(info_.size() - 1);
    return c;
}

Snapshot Stats::snapshot() {
    for (const auto& sync : syncs_) sync();
    return {values_.begin(), values_.end()};
}

std::vector<std::string> stall_names_of(std::string_view enumerators) {
    std::vector<std::string> out;
    std::string cur;
    auto flush = [&] {
        if (!cur.empty()) out.push_back(cur);
        cur.clear();
    };
    for (char ch : enumerators) {
        const auto c = static_cast<unsigned char>(ch);
        if (ch == ',') {
            flush();
        } else if (std::isupper(c)) {
            if (!cur.empty()) cur += '_';
            cur += char(std::tolower(c));
        } else if (!std::isspace(c)) {
            cur += ch;
        }
    }
    flush();
    return out;
}

}  // namespace gpusim::gpu
