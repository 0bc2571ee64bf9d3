#include "trace/callset.hpp"

#include "common/error.hpp"

namespace gpusim::trace {

namespace {

bool starts(const std::string& s, const char* p) {
    return s.rfind(p, 0) == 0;
}

uint64_t number(const std::string& s, const std::string& what, const std::string& part) {
    if (s.empty() || s.find_first_not_of("0123456789") != std::string::npos)
        fail("{} '{}': expected call numbers, ranges like 10-20, frame, draw or readpixels", what,
             part);
    return std::stoull(s);
}

}  // namespace

CallSet::CallSet(const std::string& text, const std::string& what) {
    size_t at = 0;
    while (at <= text.size()) {
        const size_t comma = text.find(',', at);
        const std::string part =
            text.substr(at, comma == std::string::npos ? std::string::npos : comma - at);
        if (part == "frame") {
            frames_ = true;
        } else if (part == "draw") {
            draws_ = true;
        } else if (part == "readpixels") {
            readpixels_ = true;
        } else if (const size_t dash = part.find('-'); dash != std::string::npos) {
            const uint64_t a = number(part.substr(0, dash), what, part);
            const uint64_t b = number(part.substr(dash + 1), what, part);
            if (b < a) fail("{} '{}': a range runs from the smaller call number", what, part);
            ranges_.emplace_back(a, b);
        } else {
            const uint64_t n = number(part, what, part);
            ranges_.emplace_back(n, n);
        }
        if (comma == std::string::npos) break;
        at = comma + 1;
    }
}

bool CallSet::is_present(const std::string& n) {
    return n == "eglSwapBuffers" || n == "glXSwapBuffers" || n == "eglSwapBuffersWithDamageKHR" ||
           n == "eglSwapBuffersWithDamageEXT";
}

bool CallSet::is_draw(const std::string& n) {
    return starts(n, "glDraw") || starts(n, "glMultiDraw") || n == "glClear" ||
           starts(n, "glClearBuffer");
}

bool CallSet::is_readpixels(const std::string& n) {
    return n == "glReadPixels" || n == "glReadnPixels" || n == "glReadnPixelsARB" ||
           n == "glReadnPixelsEXT" || n == "glReadnPixelsKHR";
}

bool CallSet::contains(uint64_t no, const std::string& name) const {
    for (const auto& [a, b] : ranges_)
        if (no >= a && no <= b) return true;
    return (frames_ && is_present(name)) || (draws_ && is_draw(name)) ||
           (readpixels_ && is_readpixels(name));
}

}  // namespace gpusim::trace
