#include "mem/cache.hpp"

#include <bit>

#include "common/error.hpp"

namespace gpusim::mem {

Cache::Cache(const CacheGeometry& g) : g_(g) {
    if (!g.ways || !g.line_bytes || g.size_bytes < g.ways * g.line_bytes)
        fail("cache of {} bytes cannot hold {} ways of {}-byte lines", g.size_bytes, g.ways,
             g.line_bytes);
    sets_ = g.sets();
    if (!std::has_single_bit(sets_))
        fail(
            "cache of {} bytes with {} ways of {}-byte lines has {} sets; the set count must be a "
            "power of two",
            g.size_bytes, g.ways, g.line_bytes, sets_);
    set_mask_ = sets_ - 1;
    ways_.resize(size_t(sets_) * g.ways);
}

Cache::Way* Cache::find(uint64_t line) {
    Way* set = &ways_[size_t(line & set_mask_) * g_.ways];
    for (uint32_t w = 0; w < g_.ways; ++w)
        if (set[w].valid && set[w].tag == line) return &set[w];
    return nullptr;
}

bool Cache::contains(uint64_t line) const {
    return find(line) != nullptr;
}

bool Cache::access(uint64_t line, bool write) {
    Way* w = find(line);
    if (!w) {
        ++c_.misses;
        return false;
    }
    ++c_.hits;
    if (g_.replacement == Replacement::LRU) w->stamp = ++clock_;
    if (write) w->dirty = true;
    return true;
}

Cache::Victim Cache::fill(uint64_t line, bool dirty, uint8_t owner) {
    if (Way* w = find(line)) {  // already there (filled by an earlier miss)
        w->dirty |= dirty;
        w->owner = owner;
        return {};
    }
    Way* set = &ways_[size_t(line & set_mask_) * g_.ways];
    Way* v = nullptr;
    for (uint32_t w = 0; w < g_.ways && !v; ++w)
        if (!set[w].valid) v = &set[w];
    Victim out;
    if (!v) {
        v = &set[0];
        for (uint32_t w = 1; w < g_.ways; ++w)
            if (set[w].stamp < v->stamp) v = &set[w];
        out = {true, v->dirty, v->owner, v->tag};
        ++c_.evictions;
        if (v->dirty) ++c_.writebacks;
    }
    *v = Way{line, ++clock_, true, dirty, owner};
    return out;
}

void Cache::invalidate_all() {
    for (Way& w : ways_) w = Way{};
}

}  // namespace gpusim::mem
