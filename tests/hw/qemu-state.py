#!/usr/bin/env python3
"""What the CPUs of a frozen guest are doing, from qemu's monitor (tests/hw/run.sh).

    qemu-state.py MONITOR_SOCKET KALLSYMS OUT

When the guest's kernel stops (no heartbeat), nothing inside it can report, so run.sh
asks qemu: each vCPU's registers (`info registers -a`) and the words of its kernel stack,
symbolised with the guest's own /proc/kallsyms (text symbols, written by guest-tests.sh
after the drivers are loaded). A word of the stack that points into kernel text is a
return address or a stale one: the list reads like a rough backtrace, innermost first.
Writes the full report to OUT and prints one line per CPU: RIP and the first symbols.
"""
import bisect
import re
import socket
import sys
import time

STACK_WORDS = 96


def monitor(path):
    s = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    s.settimeout(10)
    s.connect(path)

    def read_prompt():
        data = b""
        while not data.endswith(b"(qemu) "):
            chunk = s.recv(65536)
            if not chunk:
                break
            data += chunk
        return data.decode(errors="replace")

    read_prompt()  # the banner

    def command(text):
        s.sendall(text.encode() + b"\n")
        out = read_prompt()
        out = re.sub(r"\x1b\[[0-9;]*[A-Za-z]", "", out)  # the monitor's line editing
        lines = out.replace("\r", "").split("\n")
        return "\n".join(l for l in lines[1:] if not l.startswith("(qemu)"))

    return command


def load_symbols(path):
    syms = []
    try:
        with open(path) as f:
            for line in f:
                parts = line.split()
                if len(parts) >= 3:  # address, type, name [module]
                    syms.append((int(parts[0], 16), " ".join(parts[2:])))
    except OSError:
        pass
    syms.sort()
    return [a for a, _ in syms], [n for _, n in syms]


def symbolise(addrs, names, value):
    i = bisect.bisect_right(addrs, value) - 1
    if i < 0 or value - addrs[i] > 0x4000:  # beyond any plausible function size
        return None
    return "%s+0x%x" % (names[i], value - addrs[i])


def main():
    sock, kallsyms, out_path = sys.argv[1:4]
    addrs, names = load_symbols(kallsyms)
    command = monitor(sock)
    command("stop")  # freeze the picture while it is read
    regs = command("info registers -a")
    cpus = re.split(r"(?m)^(?=CPU#\d+)", regs)
    report, summary = [], []
    for block in cpus:
        m = re.match(r"CPU#(\d+)", block)
        if not m:
            continue
        cpu = int(m.group(1))
        rip = int(re.search(r"RIP=([0-9a-f]+)", block).group(1), 16)
        rsp = int(re.search(r"RSP=([0-9a-f]+)", block).group(1), 16)
        command("cpu %d" % cpu)
        words = []
        dump = command("x/%dgx 0x%x" % (STACK_WORDS, rsp))
        for line in dump.split("\n"):
            words += [int(w, 16) for w in re.findall(r"0x([0-9a-f]{16})", line.split(":", 1)[-1])]
        frames = [s for s in (symbolise(addrs, names, w) for w in words) if s]
        here = symbolise(addrs, names, rip) or "0x%x" % rip
        report.append("== CPU %d: RIP %s (0x%x), RSP 0x%x" % (cpu, here, rip, rsp))
        report.append(block.strip())
        report.append("-- kernel text addresses on its stack, innermost first:")
        report += ["     " + f for f in frames]
        summary.append("cpu%d %s | %s" % (cpu, here, " < ".join(dict.fromkeys(frames[:12]))))
    with open(out_path, "w") as f:
        f.write("guest frozen, read at %s\n" % time.strftime("%H:%M:%S"))
        f.write("\n".join(report) + "\n")
    print("\n".join(summary))


if __name__ == "__main__":
    main()
