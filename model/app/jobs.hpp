#pragma once

// Child `gpusim run` processes for sweeps and regressions: each job runs in
// its own folder with its output in log.txt, several at once.

#include <functional>
#include <string>
#include <vector>

#include "app/sweep.hpp"

namespace gpusim::app {

std::string self_exe();

// Runs `gpusim run TRACE -o DIR -q ARGS...` for each job, `jobs` at a time,
// with a progress line (unless quiet). `finished` gets each job's exit code,
// the tail of its log when it failed, and its wall seconds.
void run_jobs(const std::vector<const sweep::Job*>& todo, unsigned jobs, bool quiet,
              const std::string& label,
              const std::function<void(const sweep::Job&, int code, const std::string& error,
                                       double secs)>& finished);

unsigned default_jobs();

}  // namespace gpusim::app
