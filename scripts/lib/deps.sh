# shellcheck shell=bash
# Debian packages the project needs, grouped by purpose, and a helper that installs the missing ones.
# Sourced by scripts/build, scripts/test, scripts/demo, scripts/bench and docker/Dockerfile. Uses the machine's
# configured apt sources.

KART_BUILD_PACKAGES=(
  build-essential cmake pkg-config ninja-build
  libfastrtps-dev libfastcdr-dev fastddsgen fastdds-tools
  libpcl-dev libopencv-dev libeigen3-dev
  libyaml-cpp-dev libcli11-dev libpcap-dev nlohmann-json3-dev
  libgtest-dev libgmock-dev libbenchmark-dev
)
# What the built `kart` program needs at run time, and nothing to build with: the packages that own the shared
# libraries it links directly (readelf -d build/bin/kart | grep NEEDED, then dpkg -S on each; libc6, libstdc++6 and
# libgcc-s1 are in every Debian base); apt brings what those need. The runtime stage of docker/Dockerfile installs
# these (kart_install_runtime_packages) and fails its build if `ldd` finds a library missing.
KART_RUNTIME_PACKAGES=(
  libfastrtps2.9 libfastcdr1
  libpcl-common1.13 libpcl-io1.13 libpcl-segmentation1.13
  libopencv-core406 libopencv-imgproc406 libopencv-imgcodecs406 libopencv-highgui406
  libyaml-cpp0.7 libpcap0.8
)
# Tools used only by some test labels; a label whose tools are missing is skipped with the reason.
KART_TEST_PACKAGES=(
  tshark clang libclang-rt-14-dev
  qemu-system-x86 linux-image-amd64 busybox-static can-utils cpio kmod
  iproute2 podman debootstrap runc docker.io docker-compose   # docker.io, docker-compose: container_docker
  openssl
  python3 valgrind   # scripts/soak (label soak); valgrind for its --massif
  gdb                # test_faults: where a participant that stops answering hangs, in the failure message
  xvfb                             # kart view's window under a virtual X server (test_view)
)

kart_missing_packages() {
  local missing=() p
  for p in "$@"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  echo "${missing[@]}"
}

# kart_install_packages PKG... : installs what is missing (as root, or through sudo), non-interactively.
kart_install_packages() {
  local missing
  missing=$(kart_missing_packages "$@")
  [ -z "$missing" ] && return 0
  echo "installing Debian packages: $missing"
  local sudo=""
  if [ "$(id -u)" -ne 0 ]; then
    command -v sudo >/dev/null 2>&1 || { echo "error: need root or sudo to install: $missing" >&2; return 1; }
    sudo="sudo"
  fi
  # Wireshark asks whether non-root users may capture; answer it so the install never waits.
  echo "wireshark-common wireshark-common/install-setuid boolean false" | $sudo debconf-set-selections 2>/dev/null || true
  $sudo env DEBIAN_FRONTEND=noninteractive apt-get update -q >/dev/null || true
  # shellcheck disable=SC2086
  $sudo env DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends $missing
}

# kart_install_runtime_packages : the run-time libraries of `kart` only (a container image's runtime stage), then
# apt's downloaded archives are dropped, as they would only make the image larger.
kart_install_runtime_packages() {
  kart_install_packages "${KART_RUNTIME_PACKAGES[@]}"
  apt-get clean 2>/dev/null || true
}
