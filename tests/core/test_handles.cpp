// core's handle owners (UniqueFd, Mapping, UniqueFile), errnoText and the process log:
// every handle is released exactly once, by whoever holds it last.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/mman.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <utility>

#include "core/handles.h"
#include "core/log.h"
#include "core/result.h"
#include "test_data.h"

namespace am {
namespace {

bool fdIsOpen(int fd) {
    return ::fcntl(fd, F_GETFD) != -1;
}

// A page that is mapped answers msync; an unmapped one fails with ENOMEM.
bool pageIsMapped(void* address) {
    return ::msync(address, static_cast<size_t>(::sysconf(_SC_PAGESIZE)), MS_ASYNC) == 0;
}

TEST(UniqueFd, ClosesWhenDestroyedAndMovesOwnership) {
    int raw = -1;
    {
        UniqueFd fd(::open("/dev/null", O_RDONLY | O_CLOEXEC));
        ASSERT_TRUE(fd.isValid());
        raw = fd.get();
        UniqueFd moved(std::move(fd));
        EXPECT_FALSE(fd.isValid());  // NOLINT: the moved-from state is specified
        EXPECT_EQ(fd.get(), -1);
        EXPECT_EQ(moved.get(), raw);
        UniqueFd assigned;
        assigned = std::move(moved);
        EXPECT_EQ(assigned.get(), raw);
        EXPECT_TRUE(fdIsOpen(raw));
    }
    EXPECT_FALSE(fdIsOpen(raw));
}

TEST(UniqueFd, ResetClosesTheOldDescriptorAndReleaseKeepsItOpen) {
    UniqueFd fd(::open("/dev/null", O_RDONLY | O_CLOEXEC));
    const int first = fd.get();
    fd.reset(::open("/dev/null", O_RDONLY | O_CLOEXEC));
    EXPECT_FALSE(fdIsOpen(first));
    const int second = fd.release();
    EXPECT_FALSE(fd.isValid());
    EXPECT_TRUE(fdIsOpen(second));
    ::close(second);
    EXPECT_EQ(fd.close(), 0);  // closing an empty one is no error
    UniqueFd third(::open("/dev/null", O_RDONLY | O_CLOEXEC));
    const int raw = third.get();
    EXPECT_EQ(third.close(), 0);
    EXPECT_FALSE(third.isValid());
    EXPECT_FALSE(fdIsOpen(raw));
}

TEST(Mapping, UnmapsWhenDestroyedAndMovesOwnership) {
    const size_t page = static_cast<size_t>(::sysconf(_SC_PAGESIZE));
    void* address = nullptr;
    {
        Mapping map(2 * page, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1);
        ASSERT_TRUE(map.isValid());
        EXPECT_EQ(map.size(), 2 * page);
        map.data()[page] = 42;
        address = map.data();
        Mapping moved(std::move(map));
        EXPECT_FALSE(map.isValid());  // NOLINT: the moved-from state is specified
        EXPECT_EQ(map.size(), 0u);
        EXPECT_EQ(moved.data()[page], 42);
        EXPECT_TRUE(pageIsMapped(address));
    }
    EXPECT_FALSE(pageIsMapped(address));
}

TEST(Mapping, FailureIsEmptyWithErrno) {
    UniqueFd fd(::open("/dev/null", O_WRONLY | O_CLOEXEC));
    errno = 0;
    Mapping map(4096, PROT_READ, MAP_SHARED, fd.get());  // a write-only fd cannot be read
    EXPECT_FALSE(map.isValid());
    EXPECT_EQ(map.data(), nullptr);
    EXPECT_EQ(map.size(), 0u);
    EXPECT_EQ(errno, EACCES);
}

TEST(UniqueFile, CloseFlushesAndDestructionCloses) {
    const std::string path = test::scratchDir("unique_file") + "/f.txt";
    int raw = -1;
    {
        UniqueFile file(path.c_str(), "w");
        ASSERT_TRUE(file.isValid());
        raw = ::fileno(file.get());
        std::fputs("one line\n", file.get());
        UniqueFile moved(std::move(file));
        EXPECT_FALSE(file.isValid());  // NOLINT: the moved-from state is specified
        EXPECT_EQ(moved.close(), 0);
        EXPECT_FALSE(moved.isValid());
        EXPECT_FALSE(fdIsOpen(raw));
    }
    std::ifstream in(path);
    std::stringstream text;
    text << in.rdbuf();
    EXPECT_EQ(text.str(), "one line\n");
    {
        UniqueFile file(path.c_str(), "r");
        raw = ::fileno(file.get());
        EXPECT_TRUE(fdIsOpen(raw));
    }
    EXPECT_FALSE(fdIsOpen(raw));
}

TEST(UniqueFile, OpenFailureIsEmptyWithErrno) {
    UniqueFile file("/nonexistent/dir/f.txt", "r");
    EXPECT_FALSE(file.isValid());
    EXPECT_EQ(errnoText(errno), "No such file or directory");
    EXPECT_EQ(file.close(), 0);
}

TEST(ErrnoText, NamesTheReason) {
    EXPECT_EQ(errnoText(ENOENT), "No such file or directory");
    EXPECT_EQ(errnoText(EACCES), "Permission denied");
    EXPECT_EQ(errnoText(EBUSY), "Device or resource busy");
}

TEST(Log, OneLineWithTheLevelAndOnlyUpToTheSetLevel) {
    testing::internal::CaptureStderr();
    setLogLevel(LogLevel::Warn);
    log(LogLevel::Warn, "camera %s: %d", "v4l2:/dev/video0", 7);
    log(LogLevel::Info, "not shown");
    setLogLevel(LogLevel::Info);
    log(LogLevel::Info, "shown");
    log(LogLevel::Debug, "not shown either");
    EXPECT_EQ(testing::internal::GetCapturedStderr(),
              "avatar-mirror: warn: camera v4l2:/dev/video0: 7\n"
              "avatar-mirror: info: shown\n");
    LogLevel level = LogLevel::Error;
    EXPECT_TRUE(parseLogLevel("debug", level));
    EXPECT_EQ(level, LogLevel::Debug);
    EXPECT_FALSE(parseLogLevel("verbose", level));
    EXPECT_EQ(level, LogLevel::Debug);
}

}  // namespace
}  // namespace am
