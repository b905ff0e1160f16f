#!/bin/sh
# PID 1 in the guest, on the host's root (read-only 9p). Mounts what the tests need, runs
# guest-tests.sh with its output on the writable "results" share, and powers off.
mount -t proc proc /proc
mount -t sysfs sys /sys
mount -t devtmpfs dev /dev
mkdir -p /dev/pts /dev/shm
mount -t devpts devpts /dev/pts
mount -t tmpfs tmpfs /dev/shm
mount -t tmpfs -o mode=0755 tmpfs /run
mount -t debugfs debugfs /sys/kernel/debug
modprobe configfs 2>/dev/null
mount -t configfs configfs /sys/kernel/config
mkdir -p /run/results /run/home /run/user /run/tmp
mount -t 9p -o trans=virtio,version=9p2000.L,msize=512000 results /run/results
# XDG_CACHE_HOME: Mesa's shader cache (it looks up the home directory in passwd, which
# is read-only /root here); llvmpipe then compiles the mirror's shaders once per boot,
# not once per run (about 10 s each under TCG).
export HOME=/run/home TMPDIR=/run/tmp XDG_RUNTIME_DIR=/run/user XDG_CACHE_HOME=/run/home/.cache
export PATH=/usr/sbin:/usr/bin:/sbin:/bin
chmod 0700 /run/user
here=$(dirname "$0")
echo "guest: running $here/guest-tests.sh"
bash "$here/guest-tests.sh" /run/results >>/run/results/guest.log 2>&1
echo "guest: tests exited with $?"
sync
umount /run/results
echo o >/proc/sysrq-trigger
sleep 10
