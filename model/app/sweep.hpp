#pragma once

// Architecture sweeps: a spec names traces, a parameter grid, a fidelity and
// the frames to run; it expands into one `gpusim run` job per trace and grid
// point. Each job's result lives in a folder named after a key over the
// simulator's version, the trace's bytes and the resolved config, so a sweep
// run again skips what it already has. Plain C++: the process pool and the
// Slurm submission are in cmd_sweep.cpp.
//
//   traces: [traces/glmark2/terrain.trace, ...]   # paths relative to the current folder
//   grid:                                          # every combination is a job
//     gpu.cores: [2, 4, 8]
//     dram.preset: [lpddr4-3200, gddr6-14000]
//   config: default                                # optional base config (name or file)
//   set: [core.clock_mhz=1200]                     # optional fixed overrides
//   fidelity: approximate                          # optional; default approximate
//   frames: 0-1                                    # optional; default every frame

#include <yaml-cpp/yaml.h>
#include <nlohmann/json.hpp>

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace gpusim::app::sweep {

struct Spec {
    std::string path;  // the spec file
    std::vector<std::string> traces;
    std::vector<std::pair<std::string, std::vector<std::string>>> grid;  // in the file's order
    std::string config;
    std::vector<std::string> sets;
    std::string fidelity = "approximate";
    std::string frames;
};

// Parses a spec; an error names the file, line and key.
Spec load_spec(const std::string& path);

struct Job {
    std::string trace;                                       // absolute
    std::vector<std::pair<std::string, std::string>> point;  // grid key = value
    std::string key;                                         // 16 hex digits
    std::string dir;                                         // OUT/jobs/<trace stem>-<key>
    std::vector<std::string> args;                           // after `gpusim run TRACE -o DIR`
};

// A YAML file, or an error naming the file (and line) and what it was for.
YAML::Node load_yaml(const std::string& path, const std::string& what);
// A whole file's bytes ("" when it cannot be read).
std::string slurp(const std::string& path);

// 64-bit FNV-1a, for keys and image hashes.
uint64_t fnv1a(const void* data, size_t n, uint64_t h = 0xcbf29ce484222325ull);
uint64_t hash_file(const std::string& path);
std::string hex64(uint64_t v);

// Every job of the spec, trace-major, grid points in odometer order (the last
// key fastest). `version` identifies the simulator (a hash of its binary);
// configs are validated here, so a bad grid value fails before anything runs.
std::vector<Job> expand(const Spec& spec, const std::string& out, const std::string& version);

// A job's state from its folder: "ok" (report.json written by this key),
// "failed" (job.json with the error), or "pending".
std::string job_status(const Job& job);

// Writes job.json for a finished job.
void record(const Job& job, int exit_code, const std::string& error, double host_seconds);

// One results row from a job's report: parameters, cycles per frame, frame
// time, bottleneck, utilisation per block, bytes per client and level, hit
// rates, DRAM bandwidth against peak and host seconds. Failed and missing jobs
// give a row with their status and error.
nlohmann::ordered_json result_row(const Job& job);

// Writes OUT/results.json and OUT/results.csv (the columns' union, in first
// appearance order); returns the rows.
std::vector<nlohmann::ordered_json> collect(const std::vector<Job>& jobs, const std::string& out);

}  // namespace gpusim::app::sweep
