#include "app/frames.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <memory>
#include <utility>

#include "common/error.hpp"

namespace gpusim::app {

namespace fs = std::filesystem;

std::string frame_name(uint32_t index) {
    return fmt::format("frame_{:04d}.png", index);
}

std::string snapshot_name(uint64_t call_no) {
    return fmt::format("{:010d}.png", call_no);
}

ImageWriter::ImageWriter(bool background) : jobs_(background, kQueue) {}

void ImageWriter::write(std::string path, func::Image img) {
    // A std::function must be copyable: the image goes in a shared pointer.
    auto held = std::make_shared<func::Image>(std::move(img));
    jobs_.run([path = std::move(path), held] { func::write_png(path, *held); });
}

void ImageWriter::finish() {
    jobs_.finish();
}

namespace {

// The images of one kind directly in `d`.
std::vector<std::pair<uint64_t, std::string>> images_in(const fs::path& d, ImageKind kind) {
    std::vector<std::pair<uint64_t, std::string>> out;
    if (!fs::is_directory(d)) return out;
    for (const auto& e : fs::directory_iterator(d)) {
        const std::string n = e.path().filename().string();
        const bool frame = n.size() == 14 && n.rfind("frame_", 0) == 0 && n.substr(10) == ".png" &&
                           n.find_first_not_of("0123456789", 6) == 10;
        const bool snap =
            n.size() == 14 && n.substr(10) == ".png" && n.find_first_not_of("0123456789") == 10;
        if (kind == ImageKind::Frames && frame)
            out.emplace_back(std::stoull(n.substr(6, 4)), e.path().string());
        else if (kind == ImageKind::Snapshots && snap)
            out.emplace_back(std::stoull(n.substr(0, 10)), e.path().string());
    }
    std::sort(out.begin(), out.end());
    return out;
}

}  // namespace

ImageList list_images(const std::string& dir, std::optional<ImageKind> want) {
    const fs::path d = dir;
    if (!fs::is_directory(d)) fail("{}: not a folder of frames or snapshots", dir);
    if (!want) {
        if (!images_in(d, ImageKind::Snapshots).empty() ||
            (fs::is_directory(d / "snapshots") && !fs::is_directory(d / "frames")))
            want = ImageKind::Snapshots;
        else
            want = ImageKind::Frames;
    }
    ImageList l;
    l.kind = *want;
    const fs::path sub = d / (*want == ImageKind::Frames ? "frames" : "snapshots");
    l.images = images_in(d, *want);
    if (l.images.empty() && fs::is_directory(sub)) l.images = images_in(sub, *want);
    return l;
}

FrameDiff diff(const func::Image& a, const func::Image& b, func::Image* dimg) {
    if (a.width != b.width || a.height != b.height)
        fail("frames of different sizes: {}x{} and {}x{}", a.width, a.height, b.width, b.height);
    FrameDiff d;
    double sum = 0;
    if (dimg) {
        dimg->width = a.width;
        dimg->height = a.height;
        dimg->rgb.assign(a.rgb.size(), 0);
    }
    for (size_t i = 0; i < a.rgb.size(); ++i) {
        const int e = std::abs(int(a.rgb[i]) - int(b.rgb[i]));
        if (e > d.max_error) {
            const size_t px = i / 3;
            d.worst_x = int64_t(px % a.width);
            d.worst_y = int64_t(a.height - 1 - px / a.width);
            for (size_t k = 0; k < 3; ++k) {
                d.worst_a[k] = a.rgb[px * 3 + k];
                d.worst_b[k] = b.rgb[px * 3 + k];
            }
        }
        d.max_error = std::max(d.max_error, e);
        sum += double(e) * e;
        // The difference image shows each channel's error, amplified x4.
        if (dimg) dimg->rgb[i] = static_cast<uint8_t>(std::min(255, e * 4));
    }
    d.mse = a.rgb.empty() ? 0 : sum / double(a.rgb.size());
    d.psnr = d.mse == 0 ? std::numeric_limits<double>::infinity()
                        : 10.0 * std::log10(255.0 * 255.0 / d.mse);
    return d;
}

Verdict judge(const func::Image& ours, const func::Image& llvmpipe,
              const std::optional<func::Image>& softpipe) {
    Verdict v;
    v.vs_llvmpipe = diff(ours, llvmpipe).psnr;
    v.at_40db = v.vs_llvmpipe >= 40.0;
    v.matches = v.at_40db;
    if (softpipe) {
        v.vs_softpipe = diff(ours, *softpipe).psnr;
        v.mesa_apart = diff(*softpipe, llvmpipe).psnr;
        if (!v.matches && v.mesa_apart < 40.0) v.matches = v.vs_llvmpipe >= v.mesa_apart - 1.0;
    }
    return v;
}

}  // namespace gpusim::app
