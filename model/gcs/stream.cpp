#include "gcs/stream.hpp"

#include <cstring>

#include "common/error.hpp"

namespace gpusim::gcs {

namespace {
constexpr char kMagic[8] = {'G', 'P', 'U', 'S', 'I', 'M', 'C', 'S'};
// A single packet larger than this is corruption (the largest real one is a
// texture level upload).
constexpr uint32_t kMaxPacket = 1u << 30;
}  // namespace

StreamWriter::StreamWriter(const std::string& path) : path_(path) {
    out_.open(path, std::ios::binary | std::ios::trunc);
    if (!out_) fail("{}: cannot create command stream file", path);
    out_.write(kMagic, 8);
    uint32_t hdr[2] = {kStreamVersion, 0};
    out_.write(reinterpret_cast<const char*>(hdr), 8);
}

StreamWriter::~StreamWriter() {
    try {
        close();
    } catch (...) {
    }
}

void StreamWriter::packet(Packet&& p) {
    buf_.clear();
    encode_into(p, buf_);
    out_.write(reinterpret_cast<const char*>(buf_.data()),
               static_cast<std::streamsize>(buf_.size()));
    ++packets_;
}

void StreamWriter::close() {
    if (!out_.is_open()) return;
    out_.close();
    if (!out_) fail("{}: error while writing the command stream", path_);
}

StreamReader::StreamReader(const std::string& path) : path_(path) {
    in_.open(path, std::ios::binary);
    if (!in_) fail("{}: cannot open command stream file", path);
    char magic[8] = {};
    uint32_t hdr[2] = {0, 0};
    in_.read(magic, 8);
    in_.read(reinterpret_cast<char*>(hdr), 8);
    if (!in_ || std::memcmp(magic, kMagic, 8) != 0)
        fail("{}: not a gpusim command stream (no GPUSIMCS header)", path);
    if (hdr[0] != kStreamVersion)
        fail(
            "{}: command stream version {}, but this gpusim reads version {}; convert the trace "
            "again with `gpusim convert`",
            path, hdr[0], kStreamVersion);
    offset_ = 16;
}

bool StreamReader::next(Packet& p) {
    uint32_t hdr[2];
    in_.read(reinterpret_cast<char*>(hdr), 8);
    const auto got = static_cast<size_t>(in_.gcount());
    if (got == 0) return false;
    if (got < 8) fail("{}: truncated packet header at byte {}", path_, offset_);
    if (hdr[1] > kMaxPacket) fail("{}: packet at byte {} claims {} bytes", path_, offset_, hdr[1]);
    buf_.resize(8 + hdr[1]);
    std::memcpy(buf_.data(), hdr, 8);
    in_.read(reinterpret_cast<char*>(buf_.data() + 8), hdr[1]);
    if (static_cast<uint32_t>(in_.gcount()) != hdr[1])
        fail("{}: truncated packet at byte {}", path_, offset_);
    size_t used = 0;
    p = decode(buf_.data(), buf_.size(), used, fmt::format("{} byte {}", path_, offset_));
    offset_ += used;
    ++packets_;
    return true;
}

bool is_command_stream(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    char magic[8] = {};
    in.read(magic, 8);
    return in && std::memcmp(magic, kMagic, 8) == 0;
}

}  // namespace gpusim::gcs
