# shellcheck shell=bash
# Debian packages the project needs, grouped by purpose, and a helper that installs the missing ones.
# Sourced by scripts/test, scripts/demo and scripts/bench. Uses the machine's configured apt sources.

KART_BUILD_PACKAGES=(
  build-essential cmake pkg-config ninja-build
  libfastrtps-dev libfastcdr-dev fastddsgen fastdds-tools
  libpcl-dev libopencv-dev libeigen3-dev
  libyaml-cpp-dev libcli11-dev libpcap-dev
  libgtest-dev libgmock-dev libbenchmark-dev
)
# Tools used only by some test labels; a label whose tools are missing is skipped with the reason.
KART_TEST_PACKAGES=(
  tshark clang libclang-rt-14-dev
  qemu-system-x86 linux-image-amd64 busybox-static can-utils cpio kmod
  iproute2 podman debootstrap runc
  openssl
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
