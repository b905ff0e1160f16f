#!/usr/bin/env python3
"""Writes out the sandbox of a systemd unit for tests/hw/am-sandbox.c, so that the hardware
tests run the mirror under the restrictions of the unit itself and the two cannot drift.

    seccomp-list.py UNIT OUT

Read from UNIT's [Service] section: SystemCallFilter= (the groups expanded with the
installed systemd's own `systemd-analyze syscall-filter`, the same tables that systemd
applies on the board), RestrictAddressFamilies=, ProtectProc=, ProcSubset= and UMask=.
OUT has one item a line:

    syscall NAME        allowed (everything else kills the process with SIGSYS)
    errno NAME NUMBER   fails with that error (a deny-listed "~CALL:ERRNO" of the unit)
    family NUMBER NAME  a socket family socket() may open (others: EAFNOSUPPORT)
    proc OPTIONS        mount options of the process's own /proc
    umask OCTAL

Only an allow list is supported for the two filters (what the unit uses); anything else is
an error, so a change of the unit's form is noticed rather than tested wrongly.
"""
import errno
import socket
import subprocess
import sys


def service_settings(path):
    """(key, value) of each assignment in [Service], in order."""
    settings, section = [], None
    with open(path, encoding="utf-8") as f:
        for raw in f:
            line = raw.strip()
            if not line or line[0] in "#;":
                continue
            if line.startswith("["):
                section = line
                continue
            if section == "[Service]" and "=" in line:
                key, value = line.split("=", 1)
                settings.append((key.strip(), value.strip()))
    return settings


def syscall_groups():
    """{"@group": [member, ...]} from systemd-analyze, members being calls or @groups."""
    text = subprocess.run(["systemd-analyze", "syscall-filter", "--no-pager"], check=True,
                          capture_output=True, text=True).stdout
    groups, current = {}, None
    for line in text.splitlines():
        if line.startswith("@"):
            current = line.strip()
            groups[current] = []
        elif not line.strip():
            current = None
        elif current and line.startswith("    ") and not line.strip().startswith("#"):
            groups[current].append(line.strip())
    if "@system-service" not in groups:
        sys.exit("seccomp-list: systemd-analyze syscall-filter listed no @system-service")
    return groups


def expand(item, groups, seen=()):
    if not item.startswith("@"):
        return {item}
    if item not in groups:
        sys.exit(f"seccomp-list: unknown system call group {item}")
    if item in seen:
        return set()
    calls = set()
    for member in groups[item]:
        calls |= expand(member, groups, seen + (item,))
    return calls


def main():
    unit, out = sys.argv[1], sys.argv[2]
    settings = service_settings(unit)
    groups = syscall_groups()

    # systemd's rules: the first SystemCallFilter= decides allow or deny list (an allow
    # list always takes @default too); later "~" entries take calls out of an allow list,
    # later plain ones put them in; an empty assignment starts again.
    allowed = None
    errnos = {}
    families = None
    proc_opts = []
    umask = None
    for key, value in settings:
        if key == "SystemCallFilter":
            if not value:
                allowed = None
                continue
            deny = value.startswith("~")
            if allowed is None:
                if deny:
                    sys.exit("seccomp-list: the unit's first SystemCallFilter= is a deny list; "
                             "only allow lists are supported")
                allowed = expand("@default", groups)
            for entry in value.lstrip("~").split():
                name, _, err = entry.partition(":")
                calls = expand(name, groups)
                if not deny:
                    allowed |= calls
                    for call in calls:
                        errnos.pop(call, None)
                    continue
                allowed -= calls
                if err and err != "kill":
                    number = int(err) if err.isdigit() else getattr(errno, err, None)
                    if number is None:
                        sys.exit(f"seccomp-list: unknown error number {err} in {entry}")
                    errnos.update({call: number for call in calls})
                else:
                    for call in calls:
                        errnos.pop(call, None)
        elif key == "RestrictAddressFamilies":
            if not value or value == "none":
                families = set() if value == "none" else None
                continue
            if value.startswith("~"):
                sys.exit("seccomp-list: RestrictAddressFamilies= as a deny list is not supported")
            families = (families or set()) | set(value.split())
        elif key == "ProtectProc" and value in ("invisible", "noaccess", "ptraceable"):
            proc_opts.append(f"hidepid={value}")
        elif key == "ProcSubset" and value == "pid":
            proc_opts.append("subset=pid")
        elif key == "UMask":
            umask = value
    if allowed is None:
        sys.exit(f"seccomp-list: {unit} has no SystemCallFilter=")

    version = subprocess.run(["systemd-analyze", "--version"], capture_output=True,
                             text=True).stdout.split("\n")[0]
    with open(out, "w", encoding="utf-8") as f:
        f.write(f"# {unit}'s sandbox for am-sandbox, expanded with {version}\n")
        for call in sorted(allowed):
            f.write(f"syscall {call}\n")
        for call in sorted(errnos):
            f.write(f"errno {call} {errnos[call]}\n")
        for name in sorted(families or ()):
            number = getattr(socket, name, None)
            if number is None:
                sys.exit(f"seccomp-list: unknown socket family {name}")
            f.write(f"family {int(number)} {name}\n")
        if proc_opts:
            f.write(f"proc {','.join(proc_opts)}\n")
        if umask:
            f.write(f"umask {umask}\n")
    print(f"seccomp-list: {len(allowed)} system calls allowed, {len(errnos)} failing with an error, families {' '.join(sorted(families or ())) or 'any'}"
          f"{', /proc ' + ','.join(proc_opts) if proc_opts else ''} from {unit}")


if __name__ == "__main__":
    main()
