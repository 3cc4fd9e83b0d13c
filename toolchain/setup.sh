#!/usr/bin/env bash
# Installs everything convoy needs to build and test on Debian 12 (bookworm), x86_64 or
# aarch64: the Debian packages, then the reference MCAP reader's npm packages into
# tests/mcap_reader/node_modules. Idempotent: packages already present are left alone and
# nothing is fetched when all are there. Run as root (or with sudo available).
set -euo pipefail

packages=(
  build-essential cmake ninja-build pkg-config git
  libeigen3-dev            # control: fixed-size linear algebra
  libyaml-cpp-dev          # config: parameter files
  libcli11-dev             # app: command lines
  nlohmann-json3-dev       # app: JSON output
  libgtest-dev libgmock-dev  # tests
  libbenchmark-dev         # tests/bench
  coinor-libipopt-dev      # tests: IPOPT as the reference optimiser
  libboost-dev             # app/runtime: Boost.Lockfree SPSC queue (header-only)
  libsystemd-dev systemd   # convoyd: sd_notify (READY, WATCHDOG); tests: systemd-analyze verify and security
  libseccomp-dev           # systemd/sandbox/run.sh: the units' seccomp filter without PID 1 systemd
  libevdev-dev             # convoy-station --joystick: gamepads through the Linux input layer
  rt-tests stress-ng jq    # tests/bench/rt_latency.sh: cyclictest, CPU load, reading the JSON
  cyclonedds-dev cyclonedds-tools  # comms: Cyclone DDS C API, idlc, ddsperf
  libpcl-dev               # hal, perception: the LiDAR cloud type (PCL), the CropBox benchmark
  iproute2                 # convoy-launch --netns: namespaces, veth, bridge
  clang-14 libfuzzer-14-dev  # tests/fuzz: the libFuzzer target
)
# tests/mcap_reader: Node.js and npm run the reference MCAP reader. Debian's packages only
# where the machine has no node or npm: a Node.js installed otherwise (NodeSource's, which
# bundles npm and conflicts with Debian's npm package) is used as it is.
command -v node >/dev/null || packages+=(nodejs)
command -v npm >/dev/null || packages+=(npm)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "toolchain/setup.sh: all ${#packages[@]} packages present"
else
  SUDO=""
  if [ "$(id -u)" -ne 0 ]; then
    command -v sudo >/dev/null || { echo "toolchain/setup.sh: need root or sudo to install: ${missing[*]}" >&2; exit 1; }
    SUDO=sudo
  fi
  echo "toolchain/setup.sh: installing ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -qq
  $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

# The reference MCAP reader (@mcap/core) for the test McapReference.*, exactly as its
# committed lock file says (npm ci). Done once per package.json and lock file: their
# checksums are kept in node_modules, which npm ci empties first.
reader="$(cd "$(dirname "$0")/.." && pwd)/tests/mcap_reader"
for tool in node npm; do
  command -v "$tool" >/dev/null || { echo "toolchain/setup.sh: '$tool' not found: tests/mcap_reader needs Node.js and npm (Debian: apt-get install nodejs npm)" >&2; exit 1; }
done
stamp="$reader/node_modules/.convoy-setup-lock"
wanted="$(cd "$reader" && sha256sum package.json package-lock.json)"
if [ -f "$stamp" ] && [ "$(cat "$stamp")" = "$wanted" ] && [ -f "$reader/node_modules/@mcap/core/package.json" ]; then
  echo "toolchain/setup.sh: tests/mcap_reader/node_modules up to date"
else
  echo "toolchain/setup.sh: npm ci in tests/mcap_reader"
  npm ci --prefix "$reader" --no-audit --no-fund
  printf '%s\n' "$wanted" >"$stamp"
fi
