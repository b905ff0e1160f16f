// The y4m reader on arbitrary bytes (header and frames): frames, an end or an error, never
// a crash or a read past the buffers.
#include <sys/mman.h>
#include <unistd.h>

#include <cstdlib>
#include <string>

#include "file/clip_reader.h"
#include "fuzz.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    using namespace am;
    const std::string line(reinterpret_cast<const char*>(data), std::min<size_t>(size, 200));
    (void)hal::parseY4mHeader(line.substr(0, line.find('\n')));

    static const int fd = memfd_create("fuzz.y4m", 0);
    if (fd < 0 || ftruncate(fd, 0) != 0 || pwrite(fd, data, size, 0) != static_cast<ssize_t>(size))
        std::abort();
    auto reader = hal::openY4m("/proc/self/fd/" + std::to_string(fd));
    if (!reader) return 0;
    const hal::ClipInfo& info = (*reader)->info();
    if (static_cast<size_t>(info.width) * info.height > size_t{1} << 22) return 0;  // keep it quick
    std::vector<uint8_t> memory(frameBytes(PixelFormat::I420, info.width, info.height));
    Frame frame;
    layoutPlanes(frame, PixelFormat::I420, info.width, info.height, memory.data());
    for (int i = 0; i < 64 && (*reader)->read(frame) == hal::ReadStatus::Ok; ++i) {
    }
    return 0;
}
