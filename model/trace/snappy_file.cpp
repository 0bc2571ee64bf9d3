#include "trace/snappy_file.hpp"

#include <snappy.h>

#include <algorithm>
#include <cstring>

#include "common/error.hpp"

namespace gpusim::trace {

SnappyReader::SnappyReader(const std::string& path) : path_(path) {
    in_.open(path, std::ios::binary);
    if (!in_) fail("{}: cannot open trace file", path);
    in_.seekg(0, std::ios::end);
    file_size_ = static_cast<uint64_t>(in_.tellg());
    in_.seekg(0, std::ios::beg);

    unsigned char magic[4] = {0, 0, 0, 0};
    in_.read(reinterpret_cast<char*>(magic), 4);
    const auto got = static_cast<size_t>(in_.gcount());
    in_.clear();
    if (got < 2) fail("{}: not an apitrace trace: the file is {} bytes long", path, file_size_);
    if (magic[0] == 0x1f && magic[1] == 0x8b) {
        fail(
            "{}: this trace is gzip-compressed (an old apitrace format); convert it with "
            "`apitrace repack {} NEW.trace` and use the new file",
            path, path);
    }
    if (got == 4 && magic[0] == 0x28 && magic[1] == 0xb5 && magic[2] == 0x2f && magic[3] == 0xfd) {
        fail(
            "{}: this trace is zstd-compressed; convert it with `apitrace repack {} NEW.trace` "
            "and use the new file",
            path, path);
    }
    if (magic[0] != 'a' || magic[1] != 't') {
        // Brotli has no magic number, so anything else may be a brotli trace.
        fail(
            "{}: not a snappy-compressed apitrace trace (it does not start with \"at\"); if it "
            "is a brotli-compressed trace, convert it with `apitrace repack {} NEW.trace`",
            path, path);
    }
    in_.seekg(2, std::ios::beg);
    chunk_start_ = 2;
}

bool SnappyReader::next_chunk() {
    chunk_start_ = static_cast<uint64_t>(in_.tellg());
    unsigned char len_bytes[4];
    in_.read(reinterpret_cast<char*>(len_bytes), 4);
    const auto got = static_cast<size_t>(in_.gcount());
    if (got == 0) {
        in_.clear();
        buf_.clear();
        pos_ = 0;
        return false;
    }
    if (got < 4) {
        fail("{}: truncated trace: chunk header at byte {} has {} of its 4 length bytes", path_,
             chunk_start_, got);
    }
    const uint32_t len = len_bytes[0] | (len_bytes[1] << 8) | (len_bytes[2] << 16) |
                         (static_cast<uint32_t>(len_bytes[3]) << 24);
    if (len == 0) fail("{}: corrupt trace: empty chunk at byte {}", path_, chunk_start_);
    if (len > file_size_ - chunk_start_ - 4) {
        fail("{}: truncated trace: chunk at byte {} needs {} bytes but the file has {} left", path_,
             chunk_start_, len, file_size_ - chunk_start_ - 4);
    }
    compressed_.resize(len);
    in_.read(compressed_.data(), len);
    if (static_cast<size_t>(in_.gcount()) != len) {
        fail("{}: truncated trace: chunk at byte {} is incomplete", path_, chunk_start_);
    }
    size_t out_len = 0;
    if (!snappy::GetUncompressedLength(compressed_.data(), len, &out_len) || out_len > kMaxChunk) {
        fail("{}: corrupt trace: chunk at byte {} is not valid snappy data", path_, chunk_start_);
    }
    buf_.resize(out_len);
    if (!snappy::RawUncompress(compressed_.data(), len, reinterpret_cast<char*>(buf_.data()))) {
        fail("{}: corrupt trace: chunk at byte {} does not decompress", path_, chunk_start_);
    }
    pos_ = 0;
    ++chunks_;
    if (out_len == 0) return next_chunk();
    return true;
}

bool SnappyReader::read(void* dst, size_t n) {
    auto* out = static_cast<uint8_t*>(dst);
    while (n) {
        if (pos_ == buf_.size() && !next_chunk()) return false;
        size_t take = std::min(n, buf_.size() - pos_);
        std::memcpy(out, buf_.data() + pos_, take);
        out += take;
        pos_ += take;
        consumed_ += take;
        n -= take;
    }
    return true;
}

bool SnappyReader::skip(size_t n) {
    while (n) {
        if (pos_ == buf_.size() && !next_chunk()) return false;
        size_t take = std::min(n, buf_.size() - pos_);
        pos_ += take;
        consumed_ += take;
        n -= take;
    }
    return true;
}

}  // namespace gpusim::trace
