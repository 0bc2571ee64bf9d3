#include "app/jobs.hpp"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "app/progress.hpp"
#include "common/error.hpp"

extern char** environ;

namespace fs = std::filesystem;

namespace gpusim::app {

std::string self_exe() {
    return fs::read_symlink("/proc/self/exe").string();
}

unsigned default_jobs() {
    return std::max(1u, unsigned(sysconf(_SC_NPROCESSORS_ONLN)));
}

namespace {

std::string tail_of(const fs::path& p, size_t n) {
    std::ifstream in(p, std::ios::binary);
    std::ostringstream ss;
    ss << in.rdbuf();
    std::string s = ss.str();
    while (!s.empty() && (s.back() == '\n' || s.back() == '\r')) s.pop_back();
    return s.size() > n ? s.substr(s.size() - n) : s;
}

pid_t spawn_job(const sweep::Job& j) {
    fs::remove_all(j.dir);
    fs::create_directories(j.dir);
    const std::string log = (fs::path(j.dir) / "log.txt").string();
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addopen(&fa, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_adddup2(&fa, 1, 2);
    posix_spawn_file_actions_addopen(&fa, 0, "/dev/null", O_RDONLY, 0);
    std::vector<std::string> args = {self_exe(), "run", j.trace, "-o", j.dir, "-q"};
    args.insert(args.end(), j.args.begin(), j.args.end());
    std::vector<char*> argv;
    for (const auto& s : args) argv.push_back(const_cast<char*>(s.c_str()));
    argv.push_back(nullptr);
    pid_t pid = 0;
    const int rc = posix_spawn(&pid, argv[0], &fa, nullptr, argv.data(), environ);
    posix_spawn_file_actions_destroy(&fa);
    if (rc != 0) fail("cannot start {}: {}", argv[0], std::strerror(rc));
    return pid;
}

int exit_code(int status) {
    return WIFEXITED(status) ? WEXITSTATUS(status)
                             : 128 + (WIFSIGNALED(status) ? WTERMSIG(status) : 0);
}

}  // namespace

void run_jobs(
    const std::vector<const sweep::Job*>& todo, unsigned jobs, bool quiet, const std::string& label,
    const std::function<void(const sweep::Job&, int, const std::string&, double)>& finished) {
    using clock = std::chrono::steady_clock;
    Progress progress(quiet);
    std::map<pid_t, std::pair<const sweep::Job*, clock::time_point>> running;
    size_t next = 0, done = 0, failed = 0;
    const auto t0 = clock::now();
    auto show = [&] {
        const double el = std::chrono::duration<double>(clock::now() - t0).count();
        const size_t fin = done + failed, left = todo.size() - fin;
        progress.show(
            fmt::format(
                "{}: {} done, {} failed, {} remaining{}", label, done, failed, left,
                fin ? fmt::format(", ETA {}", Progress::duration(el / double(fin) * double(left)))
                    : ""),
            left == 0);
    };
    show();
    while (next < todo.size() || !running.empty()) {
        while (next < todo.size() && running.size() < std::max(1u, jobs)) {
            const sweep::Job* j = todo[next++];
            running[spawn_job(*j)] = {j, clock::now()};
        }
        int status = 0;
        const pid_t pid = waitpid(-1, &status, 0);
        if (pid < 0) fail("{}: waitpid: {}", label, std::strerror(errno));
        auto it = running.find(pid);
        if (it == running.end()) continue;
        const int code = exit_code(status);
        const sweep::Job& j = *it->second.first;
        std::string err;
        if (code != 0) {
            err = tail_of(fs::path(j.dir) / "log.txt", 2000);
            if (err.empty()) err = fmt::format("gpusim run exited with status {}", code);
        }
        finished(j, code, err,
                 std::chrono::duration<double>(clock::now() - it->second.second).count());
        (code == 0 ? done : failed)++;
        running.erase(it);
        show();
    }
    progress.done();
}

}  // namespace gpusim::app
