#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace gpusim::func {

// An 8-bit RGB image, rows top to bottom as displayed.
struct Image {
    uint32_t width = 0, height = 0;
    std::vector<uint8_t> rgb;  // width * height * 3
};

void write_png(const std::string& path, const Image& img);
Image read_png(const std::string& path);  // any 8-bit PNG; alpha is dropped

}  // namespace gpusim::func
