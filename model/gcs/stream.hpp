#pragma once

// Command stream files (.gcs): an 8-byte magic "GPUSIMCS", a 4-byte version,
// 4 reserved bytes, then packets (see packets.hpp). Read and written as a
// stream, one packet at a time.

#include <fstream>
#include <string>

#include "gcs/packets.hpp"

namespace gpusim::gcs {

// Where the driver sends its packets: a file, the GPU, a statistics pass.
class PacketSink {
  public:
    virtual ~PacketSink() = default;
    virtual void packet(Packet&& p) = 0;
};

class StreamWriter final : public PacketSink {
  public:
    explicit StreamWriter(const std::string& path);
    ~StreamWriter() override;
    void packet(Packet&& p) override;
    void close();
    uint64_t packets_written() const { return packets_; }

  private:
    std::string path_;
    std::ofstream out_;
    std::vector<uint8_t> buf_;
    uint64_t packets_ = 0;
};

class StreamReader {
  public:
    explicit StreamReader(const std::string& path);
    // False at the end of the file; a damaged packet is an Error.
    bool next(Packet& p);
    uint64_t packets_read() const { return packets_; }

  private:
    std::string path_;
    std::ifstream in_;
    uint64_t offset_ = 0;
    uint64_t packets_ = 0;
    std::vector<uint8_t> buf_;
};

// Whether the file starts with the command-stream magic.
bool is_command_stream(const std::string& path);

}  // namespace gpusim::gcs
