#include "core/standard_fds.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>

namespace am {

bool openStandardDescriptors() {
    for (int fd = 0; fd <= 2; ++fd) {
        if (::fcntl(fd, F_GETFD) >= 0 || errno != EBADF) continue;
        // open() takes the lowest free number, which is fd: the lower ones are open.
        const int null = ::open("/dev/null", O_RDWR);
        if (null < 0) return false;
        if (null != fd) {
            ::dup2(null, fd);
            ::close(null);
        }
    }
    return true;
}

}  // namespace am
