/* A process-wide heap allocation counter for scripts/soak.sh, loaded with LD_PRELOAD so
 * that the firmware binary runs unchanged (tests/common/alloc_counter.* counts inside a
 * test program only).
 *
 * Every malloc, calloc, realloc, memalign, posix_memalign, aligned_alloc, valloc and
 * pvalloc of any thread (operator new goes through malloc) adds one to a 64-bit counter;
 * the call itself is glibc's (__libc_*), so nothing else changes. When
 * AM_ALLOC_COUNTER_FILE names a file, the counter lives in that file, mapped shared, so
 * that another process reads it while this one runs (8 bytes, native order:
 * `od -An -t u8 FILE`). Allocations made before the constructor ran (by the loader and
 * libc's start) are added to it then.
 *
 *   cc -O2 -shared -fPIC -o alloc_shim.so scripts/soak-alloc-shim.c
 */
#define _GNU_SOURCE
#include <errno.h>
#include <fcntl.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <sys/mman.h>
#include <unistd.h>

extern void* __libc_malloc(size_t size);
extern void* __libc_calloc(size_t n, size_t size);
extern void* __libc_realloc(void* p, size_t size);
extern void* __libc_memalign(size_t alignment, size_t size);
extern void* __libc_valloc(size_t size);
extern void* __libc_pvalloc(size_t size);
extern void __libc_free(void* p);

static uint64_t early; /* before the file is mapped */
static uint64_t* counter = &early;

static inline void count(void) {
    __atomic_fetch_add(counter, 1, __ATOMIC_RELAXED);
}

__attribute__((constructor)) static void mapCounter(void) {
    const char* path = getenv("AM_ALLOC_COUNTER_FILE");
    if (!path || !*path) return;
    const int fd = open(path, O_RDWR | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (fd < 0) return;
    void* map = MAP_FAILED;
    if (ftruncate(fd, sizeof(uint64_t)) == 0)
        map = mmap(NULL, sizeof(uint64_t), PROT_READ | PROT_WRITE, MAP_SHARED, fd, 0);
    close(fd); /* the mapping stays: no descriptor is held, so fd counts are not disturbed */
    if (map == MAP_FAILED) return;
    uint64_t* shared = map;
    __atomic_store_n(shared, __atomic_load_n(&early, __ATOMIC_RELAXED), __ATOMIC_RELAXED);
    __atomic_store_n(&counter, shared, __ATOMIC_RELEASE);
}

void* malloc(size_t size) {
    count();
    return __libc_malloc(size);
}
void* calloc(size_t n, size_t size) {
    count();
    return __libc_calloc(n, size);
}
void* realloc(void* p, size_t size) {
    count();
    return __libc_realloc(p, size);
}
void* memalign(size_t alignment, size_t size) {
    count();
    return __libc_memalign(alignment, size);
}
void* aligned_alloc(size_t alignment, size_t size) {
    count();
    return __libc_memalign(alignment, size);
}
void* valloc(size_t size) {
    count();
    return __libc_valloc(size);
}
void* pvalloc(size_t size) {
    count();
    return __libc_pvalloc(size);
}
int posix_memalign(void** out, size_t alignment, size_t size) {
    if (alignment % sizeof(void*) != 0 || (alignment & (alignment - 1)) != 0) return EINVAL;
    count();
    void* p = __libc_memalign(alignment, size);
    if (!p && size) return ENOMEM;
    *out = p;
    return 0;
}
void free(void* p) {
    __libc_free(p);
}
