// gpusim sweep: runs a spec's jobs on a local process pool, or submits them
// to Slurm as one job array, and gathers their reports into results tables.

#include <sys/wait.h>

#include <fmt/core.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "app/commands.hpp"
#include "app/jobs.hpp"
#include "app/sweep.hpp"
#include "common/error.hpp"

namespace fs = std::filesystem;

namespace gpusim::app {

namespace {

// The simulator's version for result keys: a hash of its own binary, so a
// rebuilt model never reuses an older model's results.
std::string simulator_version() {
    return sweep::hex64(sweep::hash_file(self_exe()));
}

void record_job(const sweep::Job& j, int code, const std::string& err, double secs) {
    sweep::record(j, code, err, secs);
}

// One job in a child process, recorded (a Slurm array task).
int run_one(const sweep::Job& j) {
    int rc = 0;
    run_jobs({&j}, 1, true, "sweep",
             [&](const sweep::Job& job, int code, const std::string& err, double secs) {
                 record_job(job, code, err, secs);
                 rc = code;
             });
    return rc;
}

std::string shell_quote(const std::string& s) {
    std::string q = "'";
    for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
    return q + "'";
}

// Writes the array script and submits it; returns sbatch's exit status.
int submit_slurm(const std::vector<const sweep::Job*>& todo, const std::string& spec,
                 const std::string& out, const std::vector<std::string>& sbatch_args, bool wait) {
    const fs::path dir = fs::absolute(out);
    fs::create_directories(dir / "slurm");
    // The array's task i runs the i-th pending job, by key.
    {
        std::ofstream keys(dir / "slurm" / "tasks.txt");
        for (const auto* j : todo) keys << j->key << "\n";
    }
    const fs::path script = dir / "slurm" / "sweep.sbatch";
    {
        std::ofstream s(script);
        s << "#!/bin/bash\n";
        s << "#SBATCH --job-name=gpusim-sweep\n";
        s << fmt::format("#SBATCH --array=0-{}\n", todo.size() - 1);
        s << "#SBATCH --output=" << (dir / "slurm" / "task-%a.out").string() << "\n";
        s << "#SBATCH --ntasks=1\n#SBATCH --cpus-per-task=1\n";
        s << "# One array task per pending job: gpusim runs the job named by line\n";
        s << "# SLURM_ARRAY_TASK_ID of tasks.txt and records it in the results folder.\n";
        s << "exec " << shell_quote(self_exe()) << " sweep "
          << shell_quote(fs::absolute(spec).string()) << " -o " << shell_quote(dir.string())
          << " --task \"$SLURM_ARRAY_TASK_ID\"\n";
    }
    std::string cmd = "sbatch --parsable";
    if (wait) cmd += " --wait";
    for (const auto& a : sbatch_args) cmd += " " + shell_quote(a);
    cmd += " " + shell_quote(script.string());
    fmt::print(stderr, "sweep: submitting {} jobs to Slurm: {}\n", todo.size(), cmd);
    const int rc = std::system(cmd.c_str());
    return WIFEXITED(rc) ? WEXITSTATUS(rc) : 1;
}

}  // namespace

Runner add_sweep(CLI::App& app) {
    auto* cmd = app.add_subcommand(
        "sweep",
        "Run a grid of configs over traces (locally or on Slurm) and tabulate the results");
    struct Opts {
        std::string spec, out = "sweep-out";
        unsigned jobs = 0;
        bool slurm = false, wait = false, collect = false, quiet = false, dry = false;
        std::vector<std::string> sbatch;
        int task = -1;
    };
    auto o = std::make_shared<Opts>();
    cmd->add_option("spec", o->spec,
                    "sweep spec (YAML: traces, grid, config, set, fidelity, frames)")
        ->required();
    cmd->add_option("-o,--out", o->out, "results folder (jobs/, results.csv, results.json)");
    cmd->add_option("-j,--jobs", o->jobs, "local mode: jobs at once (default: the number of CPUs)");
    cmd->add_flag("--slurm", o->slurm,
                  "submit the pending jobs to Slurm as one job array (sbatch --array)");
    cmd->add_option("--sbatch", o->sbatch,
                    "an option passed to sbatch, e.g. --sbatch=--partition=gpu (repeatable)")
        ->allow_extra_args(false);
    cmd->add_flag("--wait", o->wait, "with --slurm: wait for the array to finish, then collect");
    cmd->add_flag("--collect", o->collect,
                  "only gather the jobs' results into results.csv and results.json");
    cmd->add_flag("--dry-run", o->dry, "list the jobs and their state, run nothing");
    cmd->add_flag("-q,--quiet", o->quiet, "no progress line");
    cmd->add_option("--task", o->task,
                    "(used by the Slurm array) run the pending job of this array index")
        ->group("");
    return [o] {
        const sweep::Spec spec = sweep::load_spec(o->spec);
        const std::vector<sweep::Job> jobs = sweep::expand(spec, o->out, simulator_version());
        if (o->task >= 0) {
            std::ifstream keys(fs::path(o->out) / "slurm" / "tasks.txt");
            std::string key;
            for (int i = 0; i <= o->task && std::getline(keys, key); ++i) {
            }
            if (key.empty())
                fail("sweep: no task {} in {}", o->task,
                     (fs::path(o->out) / "slurm" / "tasks.txt").string());
            for (const auto& j : jobs)
                if (j.key == key) return run_one(j);
            fail("sweep: task {} names job {}, which {} does not give with this simulator", o->task,
                 key, o->spec);
        }
        std::vector<const sweep::Job*> todo;
        size_t have = 0;
        for (const auto& j : jobs) {
            if (sweep::job_status(j) == "ok")
                ++have;
            else
                todo.push_back(&j);
        }
        if (o->dry) {
            for (const auto& j : jobs) {
                std::string p;
                for (const auto& [k, v] : j.point) p += fmt::format(" {}={}", k, v);
                fmt::print("{:<8} {} {}{}\n", sweep::job_status(j), j.key,
                           fs::path(j.trace).filename().string(), p);
            }
            return 0;
        }
        if (!o->collect) {
            if (!o->quiet)
                fmt::print(stderr, "sweep: {} jobs, {} already done, {} to run\n", jobs.size(),
                           have, todo.size());
            if (o->slurm) {
                if (!todo.empty()) {
                    const int rc = submit_slurm(todo, o->spec, o->out, o->sbatch, o->wait);
                    if (rc != 0) fail("sweep: sbatch failed with status {}", rc);
                }
                if (!o->wait) {
                    fmt::print(
                        "submitted; when the array has finished: gpusim sweep {} -o {} --collect\n",
                        o->spec, o->out);
                    return 0;
                }
            } else if (!todo.empty()) {
                run_jobs(todo, o->jobs ? o->jobs : default_jobs(), o->quiet, "sweep", record_job);
            }
        }
        const auto rows = sweep::collect(jobs, o->out);
        size_t ok = 0, failed = 0, missing = 0;
        for (const auto& r : rows) {
            const std::string s = r["status"];
            (s == "ok" ? ok : s == "failed" ? failed : missing)++;
        }
        fmt::print("{}: {} jobs: {} ok, {} failed, {} not run; results in {}\n", o->spec,
                   rows.size(), ok, failed, missing, (fs::path(o->out) / "results.csv").string());
        for (const auto& r : rows)
            if (r["status"] == "failed")
                fmt::print("  failed: {} {}: {}\n", r["trace"].get<std::string>(),
                           r["key"].get<std::string>(),
                           r["error"].get<std::string>().substr(0, 300));
        return failed || missing ? 2 : 0;
    };
}

}  // namespace gpusim::app
