#pragma once

// An on-disk cache of the shader front end's results, as Mesa keeps one
// (~/.cache/mesa_shader_cache): a replay of the same trace, or a sweep of
// one trace over many configurations, compiles the same shaders every time,
// and glslang building its built-in symbol tables is over half of a small
// trace's run. An entry holds a linked program (interface and SPIR-V) or the
// fact that a shader compiled, under a key made of everything the result
// depends on: the sources, stages, bindings and dialect, and the build IDs of
// the gpusim binary and every library it loaded (a rebuild or a new glslang
// or SPIRV-Tools misses). Each entry also stores its whole key, so a hash
// collision is a miss, never another program; an unreadable, truncated or
// foreign entry is a miss too, and is written again. Failures are never
// kept: a shader that does not compile fails with its message every time.
//
// Where: $GPUSIM_SHADER_CACHE if set ("off" turns the cache off), else
// $XDG_CACHE_HOME/gpusim/shaders, else $HOME/.cache/gpusim/shaders. The
// library's default is no cache; the gpusim binary turns it on.

#include <cstdint>
#include <filesystem>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>

#include "shader/frontend.hpp"

namespace gpusim::shader {

// A linked program as bytes, and back; decode answers nullopt for anything
// that is not exactly one encoded program.
std::string encode_program(const LinkedProgram& p);
std::optional<LinkedProgram> decode_program(std::string_view bytes);

// The build IDs of the executable and every shared object it loaded, in
// load order; empty when the executable has none (then nothing can tell two
// builds apart and the cache stays off).
std::string build_fingerprint();

class DiskCache {
  public:
    // `fingerprint` is part of every key (build_fingerprint() in gpusim).
    DiskCache(std::filesystem::path dir, std::string fingerprint);

    // The value stored under `key`, or nullopt (a miss).
    std::optional<std::string> get(std::string_view key);
    // Stores atomically (a temporary file renamed over the entry), so
    // processes sharing the folder never read half an entry. A folder that
    // cannot be written warns once on stderr and is not tried again.
    void put(std::string_view key, std::string_view value);

    const std::filesystem::path& dir() const { return dir_; }
    std::filesystem::path entry_path(std::string_view key) const;

    struct Stats {
        uint64_t hits = 0, misses = 0, writes = 0;
    };
    Stats stats() const {
        std::lock_guard<std::mutex> lock(mutex_);
        return stats_;
    }

  private:
    mutable std::mutex mutex_;
    std::filesystem::path dir_;
    std::string fingerprint_;
    bool broken_ = false;
    Stats stats_;
};

// The cache link_program and check_compiles use; nullptr (the default) for
// none. Not owned.
void set_disk_cache(DiskCache* cache);
DiskCache* disk_cache();

// The folder the environment names (see above), or nullopt when it turns
// the cache off or names nothing.
std::optional<std::filesystem::path> cache_dir_from_environment();

}  // namespace gpusim::shader
