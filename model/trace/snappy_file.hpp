#pragma once

// apitrace's snappy container (lib/trace/trace_file_snappy.cpp): the bytes
// 'a' 't', then chunks, each a 4-byte little-endian compressed length
// followed by that many bytes of raw snappy data. The file is streamed one
// chunk at a time; nothing larger than a chunk is held in memory.

#include <cstdint>
#include <fstream>
#include <string>
#include <vector>

namespace gpusim::trace {

class SnappyReader {
  public:
    // Opens `path`; a gzip, zstd or brotli trace, or a file that is not a
    // trace, is an Error that says what to do.
    explicit SnappyReader(const std::string& path);

    // Next byte, or -1 at the end of the data.
    int getc() {
        if (pos_ == buf_.size() && !next_chunk()) return -1;
        ++consumed_;
        return buf_[pos_++];
    }
    // Reads exactly n bytes; returns false (having read what there was) at EOF.
    bool read(void* dst, size_t n);
    bool skip(size_t n);

    const std::string& path() const { return path_; }
    uint64_t uncompressed_offset() const { return consumed_; }
    uint64_t compressed_offset() const { return chunk_start_; }
    uint64_t file_size() const { return file_size_; }
    uint64_t chunks_read() const { return chunks_; }
    // No apitrace chunk decompresses to more than this.
    static constexpr size_t kMaxChunk = 256u << 20;

  private:
    bool next_chunk();

    std::string path_;
    std::ifstream in_;
    uint64_t file_size_ = 0;
    uint64_t chunk_start_ = 0;
    uint64_t consumed_ = 0;
    uint64_t chunks_ = 0;
    std::vector<char> compressed_;
    std::vector<uint8_t> buf_;
    size_t pos_ = 0;
};

}  // namespace gpusim::trace
