#include "common/bytes.hpp"

#include "common/error.hpp"

namespace gpusim {

std::span<const uint8_t> ByteReader::take(uint64_t n) {
    if (n > remaining()) {
        fail("{}: truncated at byte {}: expected {} more bytes, {} left", what_, pos_, n,
             remaining());
    }
    auto s = data_.subspan(pos_, n);
    pos_ += n;
    return s;
}

}  // namespace gpusim
