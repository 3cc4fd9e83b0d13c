#!/usr/bin/env bash
# Runs a command in the sandbox convoyd@.service asks systemd for, without PID 1 systemd:
# the same user, capabilities, limits, umask, mount namespace and seccomp filter, built
# with unshare, mount, setpriv and seccomp-exec.c (libseccomp). Root only.
#
#   systemd/sandbox/run.sh BUILD_DIR COMMAND [ARG...]
#   e.g. systemd/sandbox/run.sh build/default build/default/app/convoyd --hal mock --comms off --profile 3
#   the unit's own command line (unit-command.py: its Environment=, EnvironmentFile=, ExecStart=):
#     SANDBOX_STATE=/var/lib/convoy-sandbox.unit systemd/sandbox/run.sh build/default sh -c \
#       "exec $(systemd/sandbox/unit-command.py build/default/systemd/build-tree/convoyd-mock@.service 1 --etc $PWD/config=ETC)"
#   with ETC a scratch copy of config/ holding truck-1.yaml, dds/truck-1 (toolchain/convoy-keys,
#   owned by uid 65534, key.pem 0600) and truck-1.env (CONVOY_LOG_DIR=$SANDBOX_STATE/logs).
#
# Reproduced (each as systemd 252 does it, or stricter):
#   User=, Group=, SupplementaryGroups=dialout   uid/gid 65534 (a user without a login, as
#                                                convoy is), group dialout
#   AmbientCapabilities=, CapabilityBoundingSet=CAP_SYS_NICE CAP_IPC_LOCK, NoNewPrivileges=yes
#   LimitRTPRIO=95, LimitMEMLOCK=infinity (where the caller may raise them: said when not),
#   UMask=0027
#   PrivateMounts= (a mount namespace), ProtectSystem=strict (every mount read-only),
#   ProtectHome=yes (/home, /root, /run/user empty and mode 000), PrivateTmp=yes (new
#   /tmp, /var/tmp), StateDirectory=convoy convoy/logs and WorkingDirectory= (a scratch
#   directory /var/lib/convoy-sandbox.XXXXXX, owned by the user, mode 0750, with logs/:
#   the one writable place; pass --log-dir "$SANDBOX_STATE/logs" for the field log),
#   PrivateDevices=yes (a new /dev: null zero full random urandom tty ptmx, pts, shm),
#   ProtectKernelTunables=, ProtectControlGroups= (/sys and with it /sys/fs/cgroup
#   read-only; /proc/sys hidden by ProcSubset=pid), ProtectKernelLogs= (no /dev/kmsg;
#   /proc/kmsg hidden by ProcSubset=pid), ProtectProc=invisible + ProcSubset=pid (a new
#   /proc, hidepid=invisible,subset=pid), ProtectHostname= (a UTS namespace; sethostname
#   is outside the filter), ProtectKernelModules= and ProtectClock= (their system calls
#   are outside the filter, their capabilities outside the bounding set),
#   SystemCallFilter=, SystemCallArchitectures=, RestrictAddressFamilies=,
#   MemoryDenyWriteExecute=, LockPersonality=, RestrictNamespaces= (seccomp-exec.c).
# Not reproduced: DevicePolicy=closed and DeviceAllow= (the device cgroup; here only the
# private /dev's nodes exist), RestrictSUIDSGID= (its chmod rules), RemoveIPC=, the
# /usr/lib/modules and /proc mask details of ProtectKernelModules/ProtectKernelTunables,
# KeyringMode=, Type=notify and the watchdog (no NOTIFY_SOCKET: sd_notify does nothing),
# the unit's Environment= (pass flags instead), and devices.conf (the real HAL's
# BindPaths=/dev/ttyACM0 and CAN: this is convoyd-mock@'s sandbox, which is convoyd@'s
# without that drop-in).
set -euo pipefail
[ $# -ge 2 ] || { echo "usage: $0 BUILD_DIR COMMAND [ARG...]" >&2; exit 2; }
[ "$(id -u)" -eq 0 ] || { echo "$0: run as root (namespaces, mounts, setpriv)" >&2; exit 2; }
here="$(cd "$(dirname "$0")" && pwd)"
build="$(cd "$1" && pwd)"; shift
work="$build/systemd/sandbox"
mkdir -p "$work"

# The filter: @system-service without @privileged, groups expanded as systemd expands them.
expand() {
  systemd-analyze syscall-filter "$1" | awk 'NR > 1 && NF && $1 !~ /^#/ { print $1 }' |
    while read -r s; do case $s in @*) expand "$s" ;; *) echo "$s" ;; esac; done
}
expand @system-service | sort -u >"$work/system-service.txt"
expand @privileged | sort -u >"$work/privileged.txt"
comm -23 "$work/system-service.txt" "$work/privileged.txt" >"$work/allowed-syscalls.txt"
cc -O2 -Wall -Wextra -o "$work/seccomp-exec" "$here/seccomp-exec.c" -lseccomp

# SANDBOX_STATE: a state directory chosen by the caller (made if missing).
state="${SANDBOX_STATE:-$(mktemp -d /var/lib/convoy-sandbox.XXXXXX)}"
mkdir -p "$state/logs"
chown -R 65534:65534 "$state"
chmod 0750 "$state" "$state/logs"
echo "sandbox: state directory $state" >&2

export SANDBOX_STATE="$state" SANDBOX_WORK="$work"
exec unshare --mount --uts --propagation private -- bash -euo pipefail -c '
  # ProtectSystem=strict: every mount read-only (in this namespace only).
  findmnt -rn -o TARGET | sort -u | while read -r m; do
    case $m in /proc|/proc/*|/dev|/dev/*) continue ;; esac
    mount -n -o remount,bind,ro "$m" 2>/dev/null || true
  done
  # StateDirectory=: the one writable place.
  mount -n --bind "$SANDBOX_STATE" "$SANDBOX_STATE"
  mount -n -o remount,bind,rw,nosuid,nodev "$SANDBOX_STATE"
  # ProtectHome=yes
  for d in /home /root /run/user; do
    if [ -d "$d" ]; then mount -n -t tmpfs -o ro,mode=000,nosuid,nodev,noexec tmpfs "$d"; fi
  done
  # PrivateTmp=yes
  mount -n -t tmpfs -o mode=1777,nosuid,nodev tmpfs /tmp
  mount -n -t tmpfs -o mode=1777,nosuid,nodev tmpfs /var/tmp
  # PrivateDevices=yes: the pseudo devices, the host pts (ptmx a node, as systemd makes it), shm.
  dev=$(mktemp -d /tmp/dev.XXXXXX)
  mount -n -t tmpfs -o mode=755,nosuid,noexec tmpfs "$dev"
  for n in null zero full random urandom tty ptmx; do cp -a "/dev/$n" "$dev/$n"; done
  mkdir "$dev/pts" "$dev/shm"
  mount -n --bind /dev/pts "$dev/pts"
  mount -n --bind /dev/shm "$dev/shm"
  ln -s /proc/self/fd "$dev/fd"; ln -s /proc/self/fd/0 "$dev/stdin"
  ln -s /proc/self/fd/1 "$dev/stdout"; ln -s /proc/self/fd/2 "$dev/stderr"
  mount -n --move "$dev" /dev
  # ProtectProc=invisible, ProcSubset=pid (this also hides /proc/sys and /proc/kmsg).
  mount -n -t proc -o nosuid,nodev,noexec,hidepid=invisible,subset=pid proc /proc
  # LimitRTPRIO=95, LimitMEMLOCK=infinity: raising a hard limit needs CAP_SYS_RESOURCE;
  # without it the limits stay as they are, said here (CAP_SYS_NICE and CAP_IPC_LOCK
  # grant SCHED_FIFO and mlockall whatever the limits).
  ulimit -r 95 2>/dev/null || echo "sandbox: LimitRTPRIO=95 not reproduced (hard limit $(ulimit -Hr), no CAP_SYS_RESOURCE)" >&2
  ulimit -l unlimited 2>/dev/null || echo "sandbox: LimitMEMLOCK=infinity not reproduced (hard limit $(ulimit -Hl) KiB, no CAP_SYS_RESOURCE)" >&2
  umask 0027
  cd "$SANDBOX_STATE"
  caps=-all,+sys_nice,+ipc_lock
  exec setpriv --reuid=65534 --regid=65534 --groups=20 --inh-caps=$caps --ambient-caps=$caps \
    --bounding-set=$caps --no-new-privs -- "$SANDBOX_WORK/seccomp-exec" "$SANDBOX_WORK/allowed-syscalls.txt" -- "$@"
' sandbox "$@"
