#pragma once

#include <cstdint>
#include <cstring>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace gpusim {

// Little-endian byte buffer writer and bounds-checked reader, used by the
// binary formats this project defines (the GPU command stream).
class ByteWriter {
  public:
    void u8(uint8_t v) { buf_.push_back(v); }
    void u16(uint16_t v) { raw(&v, 2); }
    void u32(uint32_t v) { raw(&v, 4); }
    void u64(uint64_t v) { raw(&v, 8); }
    void i32(int32_t v) { raw(&v, 4); }
    void f32(float v) { raw(&v, 4); }
    void raw(const void* p, size_t n) {
        const auto* b = static_cast<const uint8_t*>(p);
        buf_.insert(buf_.end(), b, b + n);
    }
    void str(std::string_view s) {
        u32(static_cast<uint32_t>(s.size()));
        raw(s.data(), s.size());
    }
    void bytes(std::span<const uint8_t> s) {
        u64(s.size());
        raw(s.data(), s.size());
    }
    void pad_to(size_t alignment) {
        while (buf_.size() % alignment) buf_.push_back(0);
    }
    size_t size() const { return buf_.size(); }
    std::vector<uint8_t>& data() { return buf_; }
    const std::vector<uint8_t>& data() const { return buf_; }

  private:
    std::vector<uint8_t> buf_;
};

class ByteReader {
  public:
    // `what` names the thing being read, for error messages.
    ByteReader(std::span<const uint8_t> data, std::string what)
        : data_(data), what_(std::move(what)) {}

    uint8_t u8() { return get<uint8_t>(); }
    uint16_t u16() { return get<uint16_t>(); }
    uint32_t u32() { return get<uint32_t>(); }
    uint64_t u64() { return get<uint64_t>(); }
    int32_t i32() { return get<int32_t>(); }
    float f32() { return get<float>(); }
    std::string str() {
        uint32_t n = u32();
        auto s = take(n);
        return std::string(reinterpret_cast<const char*>(s.data()), s.size());
    }
    std::span<const uint8_t> bytes() {
        uint64_t n = u64();
        return take(n);
    }
    std::span<const uint8_t> take(uint64_t n);
    void skip(uint64_t n) { take(n); }
    size_t offset() const { return pos_; }
    size_t remaining() const { return data_.size() - pos_; }
    bool done() const { return pos_ == data_.size(); }
    const std::string& what() const { return what_; }

  private:
    template <typename T>
    T get() {
        auto s = take(sizeof(T));
        T v;
        std::memcpy(&v, s.data(), sizeof(T));
        return v;
    }
    std::span<const uint8_t> data_;
    size_t pos_ = 0;
    std::string what_;
};

}  // namespace gpusim
