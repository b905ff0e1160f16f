// Runs a program as a user would, with a time limit, and captures what it prints.
#pragma once

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <functional>
#include <string>
#include <thread>
#include <vector>

namespace am::test {

struct ProcessResult {
    int exitCode = -1;  // -1: killed by the time limit or a signal
    std::string out;
    std::string err;
    bool timedOut = false;
};

inline ProcessResult runProcess(const std::vector<std::string>& argv, int timeoutS = 120,
                                const std::vector<std::string>& env = {}) {
    int outPipe[2], errPipe[2];
    ProcessResult r;
    if (pipe(outPipe) != 0 || pipe(errPipe) != 0) return r;
    const pid_t pid = fork();
    if (pid == 0) {
        dup2(outPipe[1], 1);
        dup2(errPipe[1], 2);
        close(outPipe[0]);
        close(errPipe[0]);
        const int devnull = open("/dev/null", O_RDONLY);
        dup2(devnull, 0);
        for (const std::string& e : env) putenv(const_cast<char*>(e.c_str()));
        std::vector<char*> args;
        for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
        args.push_back(nullptr);
        execv(args[0], args.data());
        _exit(127);
    }
    close(outPipe[1]);
    close(errPipe[1]);
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(timeoutS);
    pollfd fds[2] = {{outPipe[0], POLLIN, 0}, {errPipe[0], POLLIN, 0}};
    int open = 2;
    while (open > 0) {
        const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
                              deadline - std::chrono::steady_clock::now())
                              .count();
        if (left <= 0) {
            kill(pid, SIGKILL);
            r.timedOut = true;
            break;
        }
        if (poll(fds, 2, static_cast<int>(left)) <= 0) continue;
        for (int i = 0; i < 2; ++i) {
            if (fds[i].fd < 0 || !(fds[i].revents & (POLLIN | POLLHUP))) continue;
            char buf[4096];
            const ssize_t n = read(fds[i].fd, buf, sizeof buf);
            if (n <= 0) {
                close(fds[i].fd);
                fds[i].fd = -1;
                --open;
            } else {
                (i == 0 ? r.out : r.err).append(buf, static_cast<size_t>(n));
            }
        }
    }
    for (pollfd& f : fds)
        if (f.fd >= 0) close(f.fd);
    int status = 0;
    waitpid(pid, &status, 0);
    if (WIFEXITED(status)) r.exitCode = WEXITSTATUS(status);
    return r;
}

// A program left running in the background (to send it signals), its stdout and stderr
// going to files. The destructor kills it if it is still running.
class BackgroundProcess {
public:
    BackgroundProcess(const std::vector<std::string>& argv, const std::string& outPath,
                      const std::string& errPath) {
        pid_ = fork();
        if (pid_ == 0) {
            const int out = open(outPath.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
            const int err = open(errPath.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
            const int devnull = open("/dev/null", O_RDONLY);
            dup2(out, 1);
            dup2(err, 2);
            dup2(devnull, 0);
            std::vector<char*> args;
            for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
            args.push_back(nullptr);
            execv(args[0], args.data());
            _exit(127);
        }
    }
    BackgroundProcess(const BackgroundProcess&) = delete;
    BackgroundProcess& operator=(const BackgroundProcess&) = delete;
    ~BackgroundProcess() {
        if (pid_ > 0 && exitCode_ == kRunning) {
            kill(pid_, SIGKILL);
            waitpid(pid_, nullptr, 0);
        }
    }

    bool started() const { return pid_ > 0; }
    void signal(int sig) const {
        if (pid_ > 0) kill(pid_, sig);
    }
    // True while the program runs (reaps it when it has ended).
    bool running() {
        if (pid_ <= 0 || exitCode_ != kRunning) return false;
        int status = 0;
        if (waitpid(pid_, &status, WNOHANG) != pid_) return true;
        exitCode_ = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
        return false;
    }
    // Waits up to timeoutS for the program to end: its exit code, -1 for a signal, -2 if it
    // is still running (then it is killed).
    int wait(int timeoutS) {
        const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(timeoutS);
        while (running()) {
            if (std::chrono::steady_clock::now() > deadline) {
                kill(pid_, SIGKILL);
                waitpid(pid_, nullptr, 0);
                exitCode_ = -2;
                return -2;
            }
            usleep(20000);
        }
        return exitCode_;
    }

private:
    static constexpr int kRunning = -100;
    pid_t pid_ = -1;
    int exitCode_ = kRunning;
};

// Polls until `done` holds, up to timeoutS; false on a time-out.
inline bool waitFor(const std::function<bool()>& done, int timeoutS) {
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(timeoutS);
    while (std::chrono::steady_clock::now() < deadline) {
        if (done()) return true;
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    return done();
}

}  // namespace am::test
