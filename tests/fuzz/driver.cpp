// A small deterministic fuzzing driver for targets written for libFuzzer: the seeds in
// the corpus folder given as argv[1], then argv[2] (default 20000) mutations with a fixed
// seed: bit flips, byte changes, inserts, deletes, truncations and splices of seeds.
#include <fcntl.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>
#include <string>
#include <vector>

#include "fuzz.h"

namespace {

// The input being run, for the crash handler to save.
const std::string* gCurrent = nullptr;

void onCrash(int sig) {
    const int fd = open("fuzz-crash.bin", O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd >= 0 && gCurrent) {
        (void)!write(fd, gCurrent->data(), gCurrent->size());
        close(fd);
    }
    static const char msg[] = "fuzz: the crashing input is in ./fuzz-crash.bin\n";
    (void)!write(2, msg, sizeof msg - 1);
    signal(sig, SIG_DFL);
    raise(sig);
}

void run(const std::string& input) {
    gCurrent = &input;
    LLVMFuzzerTestOneInput(reinterpret_cast<const uint8_t*>(input.data()), input.size());
}

}  // namespace

int main(int argc, char** argv) {
    if (argc < 2) {
        std::fprintf(stderr, "usage: %s CORPUS_DIR [ITERATIONS]\n", argv[0]);
        return 2;
    }
    std::vector<std::string> seeds;
    for (const auto& entry : std::filesystem::directory_iterator(argv[1])) {
        std::ifstream in(entry.path(), std::ios::binary);
        seeds.emplace_back(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
    }
    if (seeds.empty()) {
        std::fprintf(stderr, "%s: no seeds in %s\n", argv[0], argv[1]);
        return 2;
    }
    const long iterations = argc > 2 ? std::atol(argv[2]) : 20000;
    for (int sig : {SIGABRT, SIGSEGV, SIGBUS, SIGFPE, SIGILL}) signal(sig, onCrash);
    for (const std::string& s : seeds) run(s);

    std::mt19937_64 rng(1);
    auto pick = [&](size_t n) { return n ? static_cast<size_t>(rng() % n) : 0; };
    const char interesting[] = {'\0', '\n', '=', '[', ']', '"', '\'', ':',    '?',   '&',
                                ' ',  '-',  '9', 'W', 'H', 'F', 'C',  '\x80', '\xff'};
    for (long i = 0; i < iterations; ++i) {
        std::string s = seeds[pick(seeds.size())];
        const int edits = 1 + static_cast<int>(pick(4));
        for (int e = 0; e < edits; ++e) {
            switch (pick(6)) {
                case 0:
                    if (!s.empty()) s[pick(s.size())] ^= static_cast<char>(1u << pick(8));
                    break;
                case 1:
                    if (!s.empty()) s[pick(s.size())] = interesting[pick(sizeof interesting)];
                    break;
                case 2:
                    s.insert(pick(s.size() + 1), 1, interesting[pick(sizeof interesting)]);
                    break;
                case 3:
                    if (!s.empty()) s.erase(pick(s.size()), 1 + pick(8));
                    break;
                case 4:
                    s.resize(pick(s.size() + 1));
                    break;
                case 5: {
                    const std::string& other = seeds[pick(seeds.size())];
                    const size_t from = pick(other.size() + 1);
                    s.insert(pick(s.size() + 1), other, from, pick(other.size() - from + 1));
                    break;
                }
            }
        }
        run(s);
    }
    std::printf("%s: %zu seeds and %ld mutations ran without a fault\n", argv[0], seeds.size(),
                iterations);
    return 0;
}
