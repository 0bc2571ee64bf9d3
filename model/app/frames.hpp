#pragma once

// Frame files: DIR/frame_NNNN.png, and the comparison against references.

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "common/background.hpp"
#include "func/png.hpp"

namespace gpusim::app {

std::string frame_name(uint32_t index);       // "frame_0003.png"
std::string snapshot_name(uint64_t call_no);  // "0000000499.png", as glretrace names it

// A folder of images: frames (frame_NNNN.png, by frame index) or snapshots
// (NNNNNNNNNN.png, by call number).
enum class ImageKind { Frames, Snapshots };
struct ImageList {
    ImageKind kind = ImageKind::Frames;
    std::vector<std::pair<uint64_t, std::string>> images;  // sorted
};
// The images of `dir`, or of `dir`/frames or `dir`/snapshots. With no
// `want`: snapshots when `dir` holds snapshot files or only a snapshots
// folder, else frames.
ImageList list_images(const std::string& dir, std::optional<ImageKind> want = std::nullopt);

// Writes PNG files on a host thread of its own, so that encoding a frame
// does not hold up the simulation; with `background` false, at once. At
// most kQueue images wait (write() then waits for the oldest to be done).
// The files are the same either way. finish() (or the destructor) waits for
// every file; finish() rethrows the first error writing one met.
class ImageWriter {
  public:
    explicit ImageWriter(bool background);
    void write(std::string path, func::Image img);
    void finish();

  private:
    static constexpr size_t kQueue = 4;
    Background jobs_;
};

struct FrameDiff {
    double psnr = 0;    // dB over the RGB channels; infinity when identical
    int max_error = 0;  // largest per-channel difference
    double mse = 0;
    // The first pixel with the largest difference, in GL window coordinates
    // (row 0 at the bottom), and its colours in each image.
    int64_t worst_x = -1, worst_y = -1;
    std::array<uint8_t, 3> worst_a{}, worst_b{};
};
FrameDiff diff(const func::Image& a, const func::Image& b, func::Image* diff_image = nullptr);

// The matching rule against Mesa's two renderers: at least 40 dB against
// llvmpipe, or, where llvmpipe and softpipe are themselves further apart than
// that, no more than 1 dB further from llvmpipe than softpipe is.
struct Verdict {
    double vs_llvmpipe = 0, vs_softpipe = 0, mesa_apart = 0;
    bool at_40db = false, matches = false;
};
Verdict judge(const func::Image& ours, const func::Image& llvmpipe,
              const std::optional<func::Image>& softpipe);

}  // namespace gpusim::app
