// am-sandbox: runs a program under the sandbox of systemd/avatar-mirror.service, for the
// hardware tests in the qemu guest, which has no systemd to apply the unit itself.
//
//   am-sandbox LIST PROGRAM [ARGS...]
//
// LIST is written from the unit by tests/hw/seccomp-list.py (its lines: `syscall NAME`,
// `errno NAME NUMBER`, `family NUMBER NAME`, `proc OPTIONS`, `umask OCTAL`). Applied as
// systemd applies them:
//   - SystemCallFilter=: a seccomp allow list; any other call kills the whole process
//     with SIGSYS (systemd's default action), which the kernel logs (audit type 1326,
//     with the call's number) and the test sees as exit 159; a deny-listed "~CALL:ERRNO"
//     fails with that error instead;
//   - RestrictAddressFamilies=: socket() of another family fails with EAFNOSUPPORT;
//   - SystemCallArchitectures=native: calls of another ABI kill the process too;
//   - ProtectProc=/ProcSubset=: the process's own /proc mount (a new mount namespace);
//   - CapabilityBoundingSet= (empty), AmbientCapabilities= (none), NoNewPrivileges=yes:
//     the program starts with no capability even as root;
//   - UMask=.
// Then it execs PROGRAM (same pid). Build: cc -O2 am-sandbox.c -lseccomp (tests/hw/run.sh).
#define _GNU_SOURCE
#include <errno.h>
#include <linux/capability.h>
#include <sched.h>
#include <seccomp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mount.h>
#include <sys/prctl.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/syscall.h>
#include <unistd.h>

#define MAX_FAMILIES 64

static void die(const char* what, int err) {
    fprintf(stderr, "am-sandbox: %s: %s\n", what, strerror(err));
    exit(126);
}

int main(int argc, char** argv) {
    if (argc < 3) {
        fprintf(stderr, "usage: am-sandbox LIST PROGRAM [ARGS...]\n");
        return 2;
    }
    FILE* list = fopen(argv[1], "r");
    if (!list) die(argv[1], errno);

    scmp_filter_ctx ctx = seccomp_init(SCMP_ACT_KILL_PROCESS);
    if (!ctx) die("seccomp_init", ENOMEM);
    // A binary tree of the call numbers rather than one comparison after another: the
    // same filter, fewer instructions per call (the guest runs them emulated).
    seccomp_attr_set(ctx, SCMP_FLTATR_CTL_OPTIMIZE, 2);
    int families[MAX_FAMILIES];
    int n_families = 0, allowed = 0, failing = 0, not_here = 0, socket_listed = 0;
    char proc_opts[256] = "";
    char line[512];
    while (fgets(line, sizeof line, list)) {
        char name[256], extra[256];
        unsigned mask;
        int number;
        if (line[0] == '#' || line[0] == '\n') continue;
        if (sscanf(line, "syscall %255s", name) == 1) {
            if (strcmp(name, "socket") == 0) {  // allowed per family below
                socket_listed = 1;
                continue;
            }
            const int nr = seccomp_syscall_resolve_name(name);
            // Calls this architecture does not have are skipped, as systemd does.
            if (nr == __NR_SCMP_ERROR || nr < 0) {
                not_here++;
                continue;
            }
            const int rc = seccomp_rule_add(ctx, SCMP_ACT_ALLOW, nr, 0);
            if (rc < 0) die(name, -rc);
            allowed++;
        } else if (sscanf(line, "errno %255s %d", name, &number) == 2) {
            const int nr = seccomp_syscall_resolve_name(name);
            if (nr == __NR_SCMP_ERROR || nr < 0) continue;
            const int rc = seccomp_rule_add(ctx, SCMP_ACT_ERRNO((unsigned)number), nr, 0);
            if (rc < 0) die(name, -rc);
            failing++;
        } else if (sscanf(line, "family %d %255s", &number, name) == 2) {
            if (n_families == MAX_FAMILIES) die("too many families", E2BIG);
            families[n_families++] = number;
        } else if (sscanf(line, "proc %255s", extra) == 1) {
            snprintf(proc_opts, sizeof proc_opts, "%s", extra);
        } else if (sscanf(line, "umask %o", &mask) == 1) {
            umask(mask);
        } else {
            fprintf(stderr, "am-sandbox: %s: cannot read the line: %s", argv[1], line);
            return 2;
        }
    }
    fclose(list);
    if (allowed == 0) die("the list allows no system call", EINVAL);

    if (socket_listed) {
        if (n_families == 0) {  // no RestrictAddressFamilies=: any family
            seccomp_rule_add(ctx, SCMP_ACT_ALLOW, SCMP_SYS(socket), 0);
        } else {
            for (int f = 0; f < AF_MAX; f++) {
                int ok = 0;
                for (int i = 0; i < n_families; i++) ok |= families[i] == f;
                const int rc =
                    seccomp_rule_add(ctx, ok ? SCMP_ACT_ALLOW : SCMP_ACT_ERRNO(EAFNOSUPPORT),
                                     SCMP_SYS(socket), 1, SCMP_A0(SCMP_CMP_EQ, (scmp_datum_t)f));
                if (rc < 0) die("socket rule", -rc);
            }
            const int rc = seccomp_rule_add(ctx, SCMP_ACT_ERRNO(EAFNOSUPPORT), SCMP_SYS(socket), 1,
                                            SCMP_A0(SCMP_CMP_GE, (scmp_datum_t)AF_MAX));
            if (rc < 0) die("socket rule", -rc);
        }
    }

    // The unit's /proc: the process's own mount of it, in a mount namespace of its own
    // (needs root, which the guest's tests have; the capabilities go below).
    if (proc_opts[0]) {
        if (unshare(CLONE_NEWNS) != 0) die("unshare(CLONE_NEWNS)", errno);
        if (mount(NULL, "/", NULL, MS_REC | MS_PRIVATE, NULL) != 0) die("making / private", errno);
        if (mount("proc", "/proc", "proc", MS_NOSUID | MS_NODEV | MS_NOEXEC, proc_opts) != 0)
            die("mounting /proc", errno);
    }

    // No capability: the bounding set emptied (an exec as root then gains none), the
    // ambient and the current sets cleared, and no new privileges.
    for (int cap = 0; prctl(PR_CAPBSET_READ, cap, 0, 0, 0) >= 0; cap++)
        if (prctl(PR_CAPBSET_DROP, cap, 0, 0, 0) != 0) die("PR_CAPBSET_DROP", errno);
    if (prctl(PR_CAP_AMBIENT, PR_CAP_AMBIENT_CLEAR_ALL, 0, 0, 0) != 0) die("PR_CAP_AMBIENT", errno);
    struct __user_cap_header_struct header = {_LINUX_CAPABILITY_VERSION_3, 0};
    struct __user_cap_data_struct data[2];
    memset(data, 0, sizeof data);
    if (syscall(SYS_capset, &header, data) != 0) die("capset", errno);
    if (prctl(PR_SET_NO_NEW_PRIVS, 1, 0, 0, 0) != 0) die("PR_SET_NO_NEW_PRIVS", errno);

    const int rc = seccomp_load(ctx);
    if (rc < 0) die("seccomp_load", -rc);
    seccomp_release(ctx);
    fprintf(stderr,
            "am-sandbox: %d system calls allowed (%d not on this architecture), %d failing "
            "with an error, %d socket families, /proc %s, no capabilities, no new privileges: "
            "%s\n",
            allowed, not_here, failing, n_families, proc_opts[0] ? proc_opts : "unchanged",
            argv[2]);
    execvp(argv[2], argv + 2);
    die(argv[2], errno);
}
