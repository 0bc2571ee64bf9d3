#include "shader/program_cache.hpp"

#include <elf.h>
#include <fmt/core.h>
#include <link.h>
#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <mutex>
#include <sstream>
#include <system_error>

#include "common/bytes.hpp"
#include "common/error.hpp"

namespace gpusim::shader {

namespace fs = std::filesystem;

namespace {

// Bumped whenever the encoding below changes.
constexpr uint32_t kProgramFormat = 1;
constexpr char kEntryMagic[8] = {'G', 'P', 'U', 'S', 'I', 'M', 'S', 'C'};
constexpr uint32_t kEntryFormat = 1;

// The byte buffers as the strings the cache stores, and back.
std::string as_string(const ByteWriter& w) {
    return std::string(w.data().begin(), w.data().end());
}
std::span<const uint8_t> as_bytes(std::string_view s) {
    return {reinterpret_cast<const uint8_t*>(s.data()), s.size()};
}
// A count of items that each take at least `min_bytes`: one larger than
// what is left cannot be right (and must not size a vector).
uint32_t count(ByteReader& in, size_t min_bytes) {
    const uint32_t n = in.u32();
    if (uint64_t(n) * min_bytes > in.remaining())
        fail("{}: a count of {} runs past the end", in.what(), n);
    return n;
}

uint64_t fnv1a(std::string_view a, std::string_view b) {
    uint64_t h = 0xcbf29ce484222325ull;
    for (std::string_view s : {a, std::string_view("\0", 1), b})
        for (unsigned char c : s) {
            h ^= c;
            h *= 0x100000001b3ull;
        }
    return h;
}

std::optional<std::string> read_file(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    if (!in) return std::nullopt;
    std::ostringstream ss;
    ss << in.rdbuf();
    if (in.bad()) return std::nullopt;
    return std::move(ss).str();
}

}  // namespace

std::string encode_program(const LinkedProgram& p) {
    ByteWriter o;
    o.u32(kProgramFormat);
    const ProgramInterface& f = p.iface;
    o.u32(static_cast<uint32_t>(f.uniforms.size()));
    for (const Uniform& u : f.uniforms) {
        o.str(u.name);
        o.u32(u.gl_type);
        o.u32(u.array_size);
        o.u32(u.location);
        o.i32(u.offset);
        o.u32(u.array_stride);
        o.u32(u.matrix_stride);
        o.i32(u.sampler_slot);
        o.u32(u.initial_unit);
        o.i32(u.explicit_location);
    }
    o.u32(static_cast<uint32_t>(f.blocks.size()));
    for (const UniformBlock& b : f.blocks) {
        o.str(b.name);
        o.u32(b.binding);
        o.u32(b.size);
        o.u32(b.initial_binding);
    }
    o.u32(static_cast<uint32_t>(f.attributes.size()));
    for (const Attribute& a : f.attributes) {
        o.str(a.name);
        o.u32(a.gl_type);
        o.u32(a.location);
        o.u32(a.slots);
    }
    o.u32(static_cast<uint32_t>(f.outputs.size()));
    for (const FragmentOutput& out : f.outputs) {
        o.str(out.name);
        o.u32(out.location);
    }
    o.u32(f.default_block_size);
    o.str(std::string(f.default_block_initial.begin(), f.default_block_initial.end()));
    o.u32(f.num_sampler_slots);
    o.u32(static_cast<uint32_t>(f.sampler_binding_slot.size()));
    for (const auto& [binding, slot] : f.sampler_binding_slot) {
        o.u32(binding);
        o.u32(slot);
    }
    o.u32(static_cast<uint32_t>(p.stages.size()));
    for (const CompiledStage& s : p.stages) {
        o.u32(static_cast<uint32_t>(s.stage));
        o.i32(s.original_version.number);
        o.u32(s.original_version.es ? 1 : 0);
        o.str(s.upgraded_source);
        o.u32(static_cast<uint32_t>(s.spirv.size()));
        for (uint32_t w : s.spirv) o.u32(w);
    }
    return as_string(o);
}

std::optional<LinkedProgram> decode_program(std::string_view bytes) try {
    ByteReader in(as_bytes(bytes), "shader cache entry");
    if (in.u32() != kProgramFormat) return std::nullopt;
    LinkedProgram p;
    ProgramInterface& f = p.iface;
    f.uniforms.resize(count(in, 32));
    for (Uniform& u : f.uniforms) {
        u.name = in.str();
        u.gl_type = in.u32();
        u.array_size = in.u32();
        u.location = in.u32();
        u.offset = in.i32();
        u.array_stride = in.u32();
        u.matrix_stride = in.u32();
        u.sampler_slot = in.i32();
        u.initial_unit = in.u32();
        u.explicit_location = in.i32();
    }
    f.blocks.resize(count(in, 16));
    for (UniformBlock& b : f.blocks) {
        b.name = in.str();
        b.binding = in.u32();
        b.size = in.u32();
        b.initial_binding = in.u32();
    }
    f.attributes.resize(count(in, 16));
    for (Attribute& a : f.attributes) {
        a.name = in.str();
        a.gl_type = in.u32();
        a.location = in.u32();
        a.slots = in.u32();
    }
    f.outputs.resize(count(in, 8));
    for (FragmentOutput& out : f.outputs) {
        out.name = in.str();
        out.location = in.u32();
    }
    f.default_block_size = in.u32();
    {
        const std::string initial = in.str();
        f.default_block_initial.assign(initial.begin(), initial.end());
    }
    f.num_sampler_slots = in.u32();
    for (uint32_t i = 0, n = count(in, 8); i < n; ++i) {
        const uint32_t binding = in.u32();
        f.sampler_binding_slot[binding] = in.u32();
    }
    p.stages.resize(count(in, 20));
    for (CompiledStage& s : p.stages) {
        const uint32_t stage = in.u32();
        if (stage >= uint32_t(kNumStages)) return std::nullopt;
        s.stage = static_cast<Stage>(stage);
        s.original_version.number = in.i32();
        s.original_version.es = in.u32() != 0;
        s.upgraded_source = in.str();
        s.spirv.resize(count(in, 4));
        for (uint32_t& w : s.spirv) w = in.u32();
    }
    if (!in.done()) return std::nullopt;
    return p;
} catch (const Error&) {  // truncated, or a count past the end
    return std::nullopt;
}

std::string build_fingerprint() {
    struct State {
        std::string out;
        bool first = true, executable_has_id = false;
    } st;
    dl_iterate_phdr(
        [](dl_phdr_info* info, size_t, void* data) -> int {
            auto& s = *static_cast<State*>(data);
            const bool executable = s.first;
            s.first = false;
            const std::string_view name = info->dlpi_name ? info->dlpi_name : "";
            // The vDSO is the kernel's, not a build of ours.
            if (name.find("linux-vdso") != std::string_view::npos) return 0;
            for (int i = 0; i < info->dlpi_phnum; ++i) {
                const ElfW(Phdr)& ph = info->dlpi_phdr[i];
                if (ph.p_type != PT_NOTE) continue;
                const auto* p =
                    reinterpret_cast<const unsigned char*>(info->dlpi_addr + ph.p_vaddr);
                size_t left = ph.p_memsz;
                while (left >= sizeof(ElfW(Nhdr))) {
                    ElfW(Nhdr) nh;
                    std::memcpy(&nh, p, sizeof nh);
                    const size_t name_sz = (nh.n_namesz + 3u) & ~size_t(3),
                                 desc_sz = (nh.n_descsz + 3u) & ~size_t(3);
                    if (sizeof nh + name_sz + desc_sz > left) break;
                    const unsigned char* nm = p + sizeof nh;
                    if (nh.n_type == NT_GNU_BUILD_ID && nh.n_namesz == 4 &&
                        std::memcmp(nm, "GNU", 4) == 0) {
                        std::string id;
                        for (uint32_t k = 0; k < nh.n_descsz; ++k)
                            id += fmt::format("{:02x}", nm[name_sz + k]);
                        s.out +=
                            fmt::format("{}={};", executable ? std::string_view("exe") : name, id);
                        if (executable) s.executable_has_id = true;
                    }
                    p += sizeof nh + name_sz + desc_sz;
                    left -= sizeof nh + name_sz + desc_sz;
                }
            }
            return 0;
        },
        &st);
    return st.executable_has_id ? st.out : std::string();
}

DiskCache::DiskCache(fs::path dir, std::string fingerprint)
    : dir_(std::move(dir)), fingerprint_(std::move(fingerprint)) {}

fs::path DiskCache::entry_path(std::string_view key) const {
    return dir_ / fmt::format("{:016x}.bin", fnv1a(fingerprint_, key));
}

std::optional<std::string> DiskCache::get(std::string_view key) {
    std::lock_guard<std::mutex> lock(mutex_);
    const std::optional<std::string> file = read_file(entry_path(key));
    auto miss = [&]() -> std::optional<std::string> {
        ++stats_.misses;
        return std::nullopt;
    };
    if (!file) return miss();
    if (file->size() < sizeof kEntryMagic ||
        std::memcmp(file->data(), kEntryMagic, sizeof kEntryMagic) != 0)
        return miss();
    try {
        ByteReader body(as_bytes(std::string_view(*file).substr(sizeof kEntryMagic)),
                        "shader cache entry");
        if (body.u32() != kEntryFormat || body.str() != fingerprint_ || body.str() != key)
            return miss();
        std::string value = body.str();
        if (!body.done()) return miss();
        ++stats_.hits;
        return value;
    } catch (const Error&) {  // truncated
        return miss();
    }
}

void DiskCache::put(std::string_view key, std::string_view value) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (broken_) return;
    ByteWriter o;
    o.u32(kEntryFormat);
    o.str(fingerprint_);
    o.str(key);
    o.str(value);
    const std::string body = as_string(o);
    static std::atomic<uint64_t> serial{0};
    const fs::path target = entry_path(key);
    const fs::path tmp = dir_ / fmt::format(".tmp-{}-{}", ::getpid(), serial++);
    std::error_code ec;
    fs::create_directories(dir_, ec);
    bool written = false;
    if (!ec) {
        std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
        out.write(kEntryMagic, sizeof kEntryMagic);
        out.write(body.data(), static_cast<std::streamsize>(body.size()));
        out.close();
        written = bool(out);
        if (written) fs::rename(tmp, target, ec);
        if (!written || ec) fs::remove(tmp, ec);
    }
    if (!written || ec) {
        broken_ = true;
        fmt::print(
            stderr,
            "gpusim: warning: shader cache {}: cannot write an entry{}{}; not caching shaders\n",
            dir_.string(), ec ? ": " : "", ec ? ec.message() : "");
        return;
    }
    ++stats_.writes;
}

namespace {
std::atomic<DiskCache*> g_cache{nullptr};
}

void set_disk_cache(DiskCache* cache) {
    g_cache = cache;
}
DiskCache* disk_cache() {
    return g_cache;
}

std::optional<fs::path> cache_dir_from_environment() {
    if (const char* d = std::getenv("GPUSIM_SHADER_CACHE")) {
        const std::string_view v(d);
        if (v.empty() || v == "off" || v == "0") return std::nullopt;
        return fs::path(v);
    }
    if (const char* x = std::getenv("XDG_CACHE_HOME"); x && *x)
        return fs::path(x) / "gpusim" / "shaders";
    if (const char* h = std::getenv("HOME"); h && *h)
        return fs::path(h) / ".cache" / "gpusim" / "shaders";
    return std::nullopt;
}

}  // namespace gpusim::shader
