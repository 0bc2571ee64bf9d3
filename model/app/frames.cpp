#include "app/frames.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <condition_variable>
#include <deque>
#include <exception>
#include <filesystem>
#include <limits>
#include <mutex>
#include <thread>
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

struct ImageWriter::Impl {
    std::mutex m;
    std::condition_variable more, room;
    std::deque<std::pair<std::string, func::Image>> queue;
    bool stop = false, busy = false;
    std::exception_ptr error;
    std::thread thread;

    void run() {
        std::unique_lock<std::mutex> lock(m);
        for (;;) {
            more.wait(lock, [&] { return stop || !queue.empty(); });
            if (queue.empty()) return;
            auto [path, img] = std::move(queue.front());
            queue.pop_front();
            busy = true;
            lock.unlock();
            std::exception_ptr e;
            try {
                func::write_png(path, img);
            } catch (...) {
                e = std::current_exception();
            }
            lock.lock();
            busy = false;
            if (e && !error) error = e;
            room.notify_all();
        }
    }
};

ImageWriter::ImageWriter(bool background) {
    if (!background) return;
    impl_ = std::make_unique<Impl>();
    impl_->thread = std::thread([this] { impl_->run(); });
}

ImageWriter::~ImageWriter() {
    if (!impl_) return;
    {
        std::lock_guard<std::mutex> lock(impl_->m);
        impl_->stop = true;
    }
    impl_->more.notify_all();
    impl_->thread.join();
}

void ImageWriter::write(std::string path, func::Image img) {
    if (!impl_) return func::write_png(path, img);
    std::unique_lock<std::mutex> lock(impl_->m);
    impl_->room.wait(lock, [&] { return impl_->queue.size() < kQueue; });
    impl_->queue.emplace_back(std::move(path), std::move(img));
    lock.unlock();
    impl_->more.notify_one();
}

void ImageWriter::finish() {
    if (!impl_) return;
    std::unique_lock<std::mutex> lock(impl_->m);
    impl_->room.wait(lock, [&] { return impl_->queue.empty() && !impl_->busy; });
    if (impl_->error) std::rethrow_exception(std::exchange(impl_->error, nullptr));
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
