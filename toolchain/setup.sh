#!/usr/bin/env bash
# Installs everything convoy needs to build and test on Debian 12 (bookworm), x86_64 or
# aarch64: the Debian packages, then the reference MCAP reader's npm packages into
# tests/mcap_reader/node_modules. Idempotent: packages already present are left alone and
# nothing is fetched when all are there. Run as root (or with sudo available).
#
#   toolchain/setup.sh                 the host build and its tests
#   toolchain/setup.sh --cross aarch64 the same, then the Jetson cross build: Debian's
#                                      arm64 architecture, g++-aarch64-linux-gnu, qemu-user
#                                      and the :arm64 libraries (the end of this file)
set -euo pipefail

cross=""
while [ $# -gt 0 ]; do
  case "$1" in
    --cross)
      [ $# -ge 2 ] || { echo "toolchain/setup.sh: --cross needs an architecture (aarch64)" >&2; exit 2; }
      cross="$2"
      shift 2
      ;;
    -h|--help)
      sed -n '2,10p' "$0"
      exit 0
      ;;
    *)
      echo "toolchain/setup.sh: unknown argument '$1' (usage: toolchain/setup.sh [--cross aarch64])" >&2
      exit 2
      ;;
  esac
done
case "$cross" in
  ""|aarch64) ;;
  *) echo "toolchain/setup.sh: --cross '$cross': only aarch64 (the Jetson) is known" >&2; exit 2 ;;
esac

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

SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO=sudo
export DEBIAN_FRONTEND=noninteractive

# install_missing WHAT PACKAGE...: apt-get install those not installed yet.
install_missing() {
  local what="$1"
  shift
  local missing=() p
  for p in "$@"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  if [ ${#missing[@]} -eq 0 ]; then
    echo "toolchain/setup.sh: all $# $what packages present"
    return
  fi
  if [ -n "$SUDO" ] && ! command -v sudo >/dev/null; then
    echo "toolchain/setup.sh: need root or sudo to install: ${missing[*]}" >&2
    exit 1
  fi
  echo "toolchain/setup.sh: installing ${missing[*]}"
  $SUDO apt-get update -qq
  $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
}

install_missing host "${packages[@]}"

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

[ "$cross" = aarch64 ] || exit 0

# The Jetson cross build (CMakePresets.json "aarch64", toolchain/aarch64-linux-gnu.cmake):
# the cross compiler, qemu-user to run the tests (CMAKE_CROSSCOMPILING_EMULATOR) and the
# arm64 builds of the libraries above, from Debian's multiarch. Host tools (idlc, node,
# systemd-analyze, openssl) stay the host's. Header-only packages (Eigen, CLI11,
# nlohmann-json) are architecture-independent: the host's serve.
if [ -n "$SUDO" ] && ! command -v sudo >/dev/null; then
  echo "toolchain/setup.sh: --cross aarch64 needs root or sudo (dpkg --add-architecture, the overlay in /opt)" >&2
  exit 1
fi
if ! dpkg --print-foreign-architectures | grep -qx arm64; then
  echo "toolchain/setup.sh: adding Debian's arm64 architecture"
  $SUDO dpkg --add-architecture arm64
  $SUDO apt-get update -qq
fi
install_missing aarch64 \
  g++-aarch64-linux-gnu qemu-user \
  libgtest-dev:arm64 libgmock-dev:arm64 libbenchmark-dev:arm64 libboost-dev:arm64 \
  libsystemd-dev:arm64 libevdev-dev:arm64 libseccomp-dev:arm64 libssl-dev:arm64 \
  cyclonedds-dev:arm64 libddsc0debian:arm64 libyaml-cpp0.7:arm64 \
  libpcl-common1.13:arm64 libpcl-filters1.13:arm64 libflann1.9:arm64 liblz4-dev:arm64 \
  libboost-system1.74-dev:arm64 libboost-filesystem1.74-dev:arm64 libboost-date-time1.74-dev:arm64 \
  libboost-iostreams1.74-dev:arm64 libboost-serialization1.74-dev:arm64

# libpcl-dev:arm64 and libyaml-cpp-dev:arm64 cannot be installed beside their amd64
# builds (they are not Multi-Arch: same; libpcl-dev:arm64 would remove the host's PCL and
# some hundred packages with it). Their headers, CMake and pkg-config files go into an
# overlay that the toolchain file puts first in CMAKE_FIND_ROOT_PATH; their .so links
# point at the arm64 runtimes installed above. flann's pkg-config file loses its hdf5
# requirement (only flann's HDF5 file I/O needs it; PCL's filters do not).
overlay="${CONVOY_CROSS_OVERLAY:-/opt/convoy-cross/aarch64}"
overlay_debs=(libpcl-dev:arm64 libyaml-cpp-dev:arm64 libflann-dev:arm64)
# The overlay is remade when a -dev package's candidate or an installed runtime changes.
overlay_want="$(for p in "${overlay_debs[@]}"; do apt-cache policy "$p" | awk -v p="$p" '/Candidate:/ {print p, $2}'; done
  dpkg-query -W -f='${Package}:${Architecture} ${Version}\n' libpcl-common1.13:arm64 libpcl-filters1.13:arm64 libyaml-cpp0.7:arm64 libflann1.9:arm64)"
if [ -f "$overlay/.convoy-overlay" ] && [ "$(cat "$overlay/.convoy-overlay")" = "$overlay_want" ]; then
  echo "toolchain/setup.sh: cross overlay $overlay up to date"
  exit 0
fi
echo "toolchain/setup.sh: making the cross overlay $overlay (${overlay_debs[*]})"
scratch="$(mktemp -d)"
trap '$SUDO rm -rf "$scratch"' EXIT
chmod 0755 "$scratch"
if id _apt >/dev/null 2>&1; then $SUDO chown _apt "$scratch"; fi  # apt downloads as its _apt user
(cd "$scratch" && $SUDO apt-get download -qq "${overlay_debs[@]}")
$SUDO rm -rf "$overlay"
$SUDO mkdir -p "$overlay"
for deb in "$scratch"/*.deb; do
  $SUDO dpkg-deb -x "$deb" "$overlay"
done
libdir="$overlay/usr/lib/aarch64-linux-gnu"
# A development link (libpcl_common.so -> libpcl_common.so.1.13) is pointed at the
# installed runtime; one whose runtime is not installed (PCL's io, visualization ...) is
# removed, so that nothing links against a library the truck would not have.
while IFS= read -r link; do
  target="$(readlink "$link")"
  case "$target" in
    /*) runtime="$target" ;;
    *) runtime="/usr/lib/aarch64-linux-gnu/$target" ;;
  esac
  if [ -e "$runtime" ]; then
    $SUDO ln -sfn "$runtime" "$link"
    # and its versioned names, which the packages' CMake target files name in the overlay
    for versioned in "/usr/lib/aarch64-linux-gnu/$(basename "$link")".*; do
      [ -e "$versioned" ] && $SUDO ln -sfn "$versioned" "$libdir/$(basename "$versioned")"
    done
  else
    $SUDO rm -f "$link"
  fi
done < <(find "$libdir" -maxdepth 1 -type l -name '*.so')
$SUDO sed -i 's/^Requires:\(.*\)\bhdf5\b/Requires:\1/' "$libdir/pkgconfig/flann.pc"
for need in libpcl_common.so libpcl_filters.so libyaml-cpp.so libflann_cpp.so; do
  [ -e "$libdir/$need" ] || { echo "toolchain/setup.sh: cross overlay: $libdir/$need has no arm64 runtime" >&2; exit 1; }
done
printf '%s\n' "$overlay_want" | $SUDO tee "$overlay/.convoy-overlay" >/dev/null
echo "toolchain/setup.sh: cross overlay ready"
