#pragma once

#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

namespace gpusim::test {

inline std::filesystem::path source_dir() {
    return GPUSIM_SOURCE_DIR;
}

struct ManifestEntry {
    std::string name;
    std::filesystem::path trace;  // absolute
    int frames = 0;
};

// The committed captures listed in traces/manifest.tsv.
inline std::vector<ManifestEntry> committed_traces() {
    std::vector<ManifestEntry> out;
    std::ifstream in(source_dir() / "traces" / "manifest.tsv");
    std::string line;
    std::getline(in, line);  // header
    while (std::getline(in, line)) {
        std::istringstream row(line);
        std::vector<std::string> cols;
        std::string col;
        while (std::getline(row, col, '\t')) cols.push_back(col);
        if (cols.size() < 5) continue;
        out.push_back({cols[0], source_dir() / "traces" / cols[1], std::stoi(cols[4])});
    }
    return out;
}

inline std::string test_name(std::string s) {
    for (auto& c : s)
        if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
    return s;
}

}  // namespace gpusim::test

namespace gpusim::test {
// GoogleTest prints parameters with this instead of their bytes.
inline void PrintTo(const ManifestEntry& e, std::ostream* os) {
    *os << e.name;
}
}  // namespace gpusim::test

namespace gpusim::test {
// Reference frames that are replay artifacts (traces/reference-notes.tsv),
// as (trace name, frame) -> the reason.
inline std::map<std::pair<std::string, int>, std::string> reference_notes() {
    std::map<std::pair<std::string, int>, std::string> out;
    std::ifstream in(source_dir() / "traces" / "reference-notes.tsv");
    std::string line;
    std::getline(in, line);
    while (std::getline(in, line)) {
        std::istringstream row(line);
        std::string name, frame, note;
        if (std::getline(row, name, '\t') && std::getline(row, frame, '\t') &&
            std::getline(row, note))
            out[{name, std::stoi(frame)}] = note;
    }
    return out;
}
}  // namespace gpusim::test
