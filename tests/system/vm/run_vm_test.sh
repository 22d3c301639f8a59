#!/bin/bash
# The SocketCAN system test: boots Debian's kernel under qemu (TCG) with a busybox initramfs that loads the CAN
# modules and runs the project's real SocketCAN backend (kart-can-probe) and the driver participant (kart-driver)
# against candump/cansend/canplayer from can-utils.
#   run_vm_test.sh PROBE DBC WORKDIR KART_DRIVER PROFILES
# Checks inside the VM:
#   1. a CAN interface that does not exist gives a clear error; vcan0 opens;
#   2. the frames kart-can-probe sends are on the bus (candump) and match the DBC: the first frame's bytes 0..6
#      as worked out by hand, every frame's CRC, rolling counter and signals (check-log);
#   3. a command stream replayed with canplayer (20 ms apart) and then stopped trips the watchdog: its brake frames (Mode
#      CONTROLLED_STOP) are on vcan1 within timeout + one period of the last command (check-trip);
#   4. garbage frames sent with cansend (bad CRC, bad length, unknown ids) are rejected and counted;
#   5. the driver participant itself on vcan2, DDS on the VM's loopback: it starts latched, braking; the kart's
#      feedback (standing still) is replayed with canplayer; commands come over DDS from `kart-driver topic pub`;
#      `kart-driver request rearm` re-arms it; its frames then carry the commanded speed; when the commands stop,
#      its watchdog brakes on the bus and latches (check-driver reads the candump log).
# Prints "KART-VM-TEST: PASS" and exits 0, or exits 1. Exits 77 (ctest's skip code) when qemu, the kernel, its CAN
# modules, busybox or can-utils are missing.
set -u
PROBE=${1:?usage: run_vm_test.sh PROBE DBC WORKDIR}
DBC=${2:?usage: run_vm_test.sh PROBE DBC WORKDIR}
WORK=${3:?usage: run_vm_test.sh PROBE DBC WORKDIR KART_DRIVER PROFILES}
KART_DRIVER=${4:?usage: run_vm_test.sh PROBE DBC WORKDIR KART_DRIVER PROFILES}
PROFILES=${5:?usage: run_vm_test.sh PROBE DBC WORKDIR KART_DRIVER PROFILES}
TIMEOUT_S=${KART_VM_TIMEOUT_S:-180}
SKIP=77

# shellcheck source=../../support/skip.sh
source "$(dirname "${BASH_SOURCE[0]}")/../../support/skip.sh"
skip() { kart_skip vm_socketcan "$* (scripts/test installs qemu-system-x86 linux-image-amd64 busybox-static can-utils cpio kmod)"; }
die() { echo "FAIL: $*"; exit 1; }

command -v qemu-system-x86_64 >/dev/null || skip "qemu-system-x86_64 not found"
command -v cpio >/dev/null || skip "cpio not found"
command -v modprobe >/dev/null || skip "modprobe (kmod) not found"
BUSYBOX=$(command -v busybox || true)
[ -n "$BUSYBOX" ] || skip "busybox not found"
file -L "$BUSYBOX" 2>/dev/null | grep -q "statically linked" || ldd "$BUSYBOX" 2>&1 | grep -q "not a dynamic" ||
  skip "$BUSYBOX is not statically linked (install busybox-static)"
CANDUMP=$(command -v candump || true)
CANSEND=$(command -v cansend || true)
CANPLAYER=$(command -v canplayer || true)
[ -n "$CANDUMP" ] && [ -n "$CANSEND" ] && [ -n "$CANPLAYER" ] || skip "candump/cansend/canplayer (can-utils) not found"
[ -x "$PROBE" ] || die "probe $PROBE is not executable"
[ -r "$DBC" ] || die "DBC $DBC is not readable"
[ -x "$KART_DRIVER" ] || die "kart-driver $KART_DRIVER is not executable"
[ -r "$PROFILES/dds/single_host.xml" ] || die "no DDS profiles in $PROFILES"

# A kernel with its modules: the running one if Debian's, else the newest /boot/vmlinuz-* with /lib/modules.
KVER=""
if [ -r "/boot/vmlinuz-$(uname -r)" ] && [ -d "/lib/modules/$(uname -r)" ]; then
  KVER=$(uname -r)
else
  for k in $(ls -1 /boot/vmlinuz-* 2>/dev/null | sort -V); do
    v=${k#/boot/vmlinuz-}
    [ -r "$k" ] && [ -d "/lib/modules/$v" ] && KVER=$v
  done
fi
[ -n "$KVER" ] || skip "no readable /boot/vmlinuz-* with matching /lib/modules (install linux-image-amd64)"
KERNEL=/boot/vmlinuz-$KVER

MODS=$(modprobe -S "$KVER" --show-depends vcan 2>/dev/null; modprobe -S "$KVER" --show-depends can-raw 2>/dev/null)
MODS=$(echo "$MODS" | awk '$1 == "insmod" { print $2 }' | awk '!seen[$0]++')
for m in can-dev vcan can can-raw; do
  echo "$MODS" | grep -q "/${m}\.ko" || skip "kernel $KVER has no $m module"
done

rm -rf "$WORK"
ROOT=$WORK/root
mkdir -p "$ROOT"/{bin,sbin,usr/bin,proc,sys,dev,tmp,modules,lib,lib64} || die "cannot create $ROOT"
cp "$BUSYBOX" "$ROOT/bin/busybox"
copy_with_libs() {  # binary, destination
  cp -L "$1" "$ROOT$2" || die "cannot copy $1"
  for lib in $(ldd "$1" 2>/dev/null | grep -o '/[^ ]*'); do
    mkdir -p "$ROOT$(dirname "$lib")"
    cp -L "$lib" "$ROOT$lib" || die "cannot copy $lib"
  done
}
copy_with_libs "$CANDUMP" /usr/bin/candump
copy_with_libs "$CANSEND" /usr/bin/cansend
copy_with_libs "$CANPLAYER" /usr/bin/canplayer
copy_with_libs "$PROBE" /usr/bin/kart-can-probe
copy_with_libs "$KART_DRIVER" /usr/bin/kart-driver
cp "$DBC" "$ROOT/kart.dbc"
cp -r "$PROFILES" "$ROOT/profiles" || die "cannot copy $PROFILES"
: > "$ROOT/modules/order"
for m in $MODS; do
  base=$(basename "$m")
  case "$m" in
    *.ko.xz) xz -dc "$m" > "$ROOT/modules/${base%.xz}"; base=${base%.xz} ;;
    *.ko.zst) zstd -qdc "$m" > "$ROOT/modules/${base%.zst}"; base=${base%.zst} ;;
    *.ko.gz) gzip -dc "$m" > "$ROOT/modules/${base%.gz}"; base=${base%.gz} ;;
    *) cp "$m" "$ROOT/modules/$base" ;;
  esac
  echo "$base" >> "$ROOT/modules/order"
done
cp "$(dirname "$0")/vm_init.sh" "$ROOT/init"
chmod +x "$ROOT/init"
(cd "$ROOT" && find . | cpio -o -H newc --quiet | gzip -1) > "$WORK/initramfs.cpio.gz" || die "cannot build the initramfs"

echo "booting $KERNEL (modules: $(tr '\n' ' ' < "$ROOT/modules/order")) under TCG, timeout ${TIMEOUT_S} s"
start_ns=$(date +%s%N)
# TCG only: -enable-kvm hangs on these machines.
timeout "$TIMEOUT_S" qemu-system-x86_64 -accel tcg -m 1024 -smp 1 -nographic -no-reboot \
  -kernel "$KERNEL" -initrd "$WORK/initramfs.cpio.gz" \
  -append "console=ttyS0 panic=-1 quiet loglevel=3 rdinit=/init" </dev/null > "$WORK/console.log" 2>&1
rc=$?
end_ns=$(date +%s%N)
tr -d '\r' < "$WORK/console.log" | grep -v '^$' | sed 's/^/  vm| /'
elapsed=$(awk -v a="$start_ns" -v b="$end_ns" 'BEGIN { printf "%.1f", (b - a) / 1e9 }')
[ $rc -eq 124 ] && die "the VM did not finish within ${TIMEOUT_S} s"
if tr -d '\r' < "$WORK/console.log" | grep -q '^KART-VM-TEST: PASS'; then
  echo "PASS: SocketCAN system test in the VM (qemu start to power-off ${elapsed} s)"
  exit 0
fi
die "no PASS marker from the VM (qemu exit code $rc, ${elapsed} s); console in $WORK/console.log"
