#!/bin/bash
# The container system test: builds the image from docker/Dockerfile with podman, offline from any registry, and
# drives a lockstep lap of the built-in track with each participant (planner, perception, driver) and the simulator
# in a container of its own, all on the host's network and IPC namespaces, as docker/compose.yaml runs them.
#   run_container_test.sh SRC WORKDIR [--build-only]
# --build-only stops after step 2 (ctest's `container_image`, which runs beside the lockstep tests: building is
# CPU, not loopback); `container_lap` then finds the image in podman's store and its build is all cache hits.
# Steps:
#   1. the base image debian:bookworm: debootstrap --variant=minbase from the mirror of the machine's configured apt
#      sources, imported into podman (kept there; the rootfs tarball is kept in WORKDIR), skipped when it exists;
#   2. podman build --pull=never (the layers stay in podman's store: a second run rebuilds only what changed);
#   3. the four containers; the simulator writes its report and picture into a mounted folder;
#   4. the report says one lap completed, no cone hit, not off track; the participants were still running and
#      stopped cleanly on SIGTERM.
# Containers are removed on every exit path. Prints "KART-CONTAINER-TEST: PASS" and exits 0, or exits 1; exits 77
# (ctest's skip code) when podman, runc, debootstrap or root are missing.
# Environment: KART_DOMAIN_ID (55), KART_CONTAINER_IMAGE (localhost/kart-system-test), KART_CONTAINER_LAP_TIMEOUT_S.
set -u
SRC=${1:?usage: run_container_test.sh SRC WORKDIR [--build-only]}
WORK=${2:?usage: run_container_test.sh SRC WORKDIR [--build-only]}
BUILD_ONLY=0
TEST_NAME=container_lap
if [ "${3:-}" = "--build-only" ]; then BUILD_ONLY=1; TEST_NAME=container_image; fi
IMAGE=${KART_CONTAINER_IMAGE:-localhost/kart-system-test:latest}
BASE_IMAGE=docker.io/library/debian:bookworm
DOMAIN=${KART_DOMAIN_ID:-55}
LAP_TIMEOUT_S=${KART_CONTAINER_LAP_TIMEOUT_S:-600}
# Verified on these machines: crun fails on hybrid cgroups, and runc needs explicit limits.
RUNTIME=(--runtime runc)
LIMITS=(--ulimit nofile=1024:1024 --ulimit nproc=4096:4096)

# shellcheck source=../../support/skip.sh
source "$(dirname "${BASH_SOURCE[0]}")/../../support/skip.sh"
# shellcheck source=ports.sh
source "$(dirname "${BASH_SOURCE[0]}")/ports.sh"
skip() { kart_skip "$TEST_NAME" "$* (scripts/test installs podman debootstrap runc; the test needs root)"; }
die() { echo "FAIL: $*"; exit 1; }
t_start=$(date +%s)
stage() { echo "== [$(( $(date +%s) - t_start )) s] $*"; }

[ "$(id -u)" -eq 0 ] || skip "needs root (debootstrap, and podman with the host's network and IPC)"
command -v podman >/dev/null || skip "podman not found"
command -v python3 >/dev/null || skip "python3 not found (reads the run report)"
command -v runc >/dev/null || [ -x /usr/sbin/runc ] || skip "runc not found"
[ -r "$SRC/docker/Dockerfile" ] || die "no $SRC/docker/Dockerfile"
mkdir -p "$WORK" || die "cannot create $WORK"

# --- 1. the base image --------------------------------------------------------------------------------------------
# The Debian mirror the machine itself installs from: the first bookworm source in sources.list or a deb822 .sources
# file (an entry with Enabled: no is left out).
apt_mirror() {
  local f
  if [ -r /etc/apt/sources.list ]; then
    awk '$1 == "deb" { i = 2; if ($2 ~ /^\[/) { while (i <= NF && $i !~ /\]$/) i++; i++ }
                       if ($(i + 1) == "bookworm") { print $i; exit } }' /etc/apt/sources.list
  fi
  for f in /etc/apt/sources.list.d/*.sources; do
    [ -r "$f" ] || continue
    awk 'function flush() { if (deb && on && suite && uri != "") print uri; deb = 0; on = 1; suite = 0; uri = "" }
         BEGIN { on = 1 }
         /^[ \t]*$/ { flush(); next }
         tolower($1) == "types:" { for (i = 2; i <= NF; i++) if ($i == "deb") deb = 1 }
         tolower($1) == "enabled:" { on = (tolower($2) != "no") }
         tolower($1) == "suites:" { for (i = 2; i <= NF; i++) if ($i == "bookworm") suite = 1 }
         tolower($1) == "uris:" { uri = $2 }
         END { flush() }' "$f"
  done
}

TARBALL=$WORK/debian-bookworm-minbase.tar
if podman image exists "$BASE_IMAGE"; then
  stage "base image $BASE_IMAGE is in podman's store"
else
  if [ ! -s "$TARBALL" ]; then
    command -v debootstrap >/dev/null || skip "debootstrap not found (needed once, to make $BASE_IMAGE)"
    MIRROR=$(apt_mirror | head -n 1)
    [ -n "$MIRROR" ] || skip "no bookworm entry in the configured apt sources to debootstrap from"
    stage "debootstrap --variant=minbase bookworm from $MIRROR"
    ROOTFS=$WORK/rootfs
    rm -rf "$ROOTFS" "$TARBALL.part"
    debootstrap --variant=minbase bookworm "$ROOTFS" "$MIRROR" > "$WORK/debootstrap.log" 2>&1 ||
      { tail -n 20 "$WORK/debootstrap.log"; die "debootstrap failed (log: $WORK/debootstrap.log)"; }
    # apt's downloaded archives would only make the image larger.
    rm -rf "$ROOTFS"/var/cache/apt/archives/*.deb "$ROOTFS"/var/lib/apt/lists/*
    tar -C "$ROOTFS" --numeric-owner -cf "$TARBALL.part" . || die "cannot pack $ROOTFS"
    mv "$TARBALL.part" "$TARBALL"
    rm -rf "$ROOTFS"
  fi
  stage "podman import $TARBALL as $BASE_IMAGE"
  podman import --change 'CMD ["bash"]' "$TARBALL" "$BASE_IMAGE" >/dev/null || die "podman import failed"
fi

# --- 2. the image -------------------------------------------------------------------------------------------------
stage "podman build $IMAGE from $SRC/docker/Dockerfile (build log: $WORK/build.log)"
previous=$(podman image inspect -f '{{.Id}}' "$IMAGE" 2>/dev/null)
# --jobs 2: the runtime stage installs its packages while the build stage compiles.
if ! podman build "${RUNTIME[@]}" --network=host --pull=never "${LIMITS[@]}" --jobs 2 \
       -f "$SRC/docker/Dockerfile" -t "$IMAGE" "$SRC" > "$WORK/build.log" 2>&1; then
  tail -n 40 "$WORK/build.log"
  die "podman build failed (log: $WORK/build.log)"
fi
# The image this build replaced would stay behind untagged; the build stages stay, they are the layer cache.
if [ -n "$previous" ] && [ "$previous" != "$(podman image inspect -f '{{.Id}}' "$IMAGE")" ]; then
  podman rmi "$previous" >/dev/null 2>&1
fi
grep -E 'STEP|Using cache' "$WORK/build.log" | sed 's/^/   /'
podman image inspect -f '   image {{.Id}} {{.Size}} bytes' "$IMAGE" | cut -c1-60
if [ "$BUILD_ONLY" -eq 1 ]; then
  stage "image built"
  echo "KART-CONTAINER-TEST: PASS (image built)"
  exit 0
fi

# --- 3. the participants and the simulator, one container each ---------------------------------------------------
# Two UDP ports on 127.0.0.1 nobody has bound (the LiDAR packets and the CAN-over-UDP bus), as `kart up` picks them.
pick_sim_ports

OUT=$WORK/out
rm -rf "$OUT" && mkdir -p "$OUT" || die "cannot create $OUT"
NAMES=()
cleanup() {
  local n
  for n in "${NAMES[@]}"; do podman rm -f -t 5 "$n" >/dev/null 2>&1; done
}
trap cleanup EXIT
trap 'exit 1' INT TERM

# A run killed outright (ctest's timeout) cannot clean up: its containers go at the next start.
stale=$(podman ps -a --filter 'name=^kart-ct-' --format '{{.Names}}')
[ -z "$stale" ] || podman rm -f -t 5 $stale >/dev/null 2>&1
tag="$$"
start() {  # name, kart arguments...
  local name="kart-ct-$1-$tag"
  shift
  NAMES+=("$name")
  podman run -d "${RUNTIME[@]}" --network=host --ipc=host "${LIMITS[@]}" --name "$name" \
    -e KART_DOMAIN_ID="$DOMAIN" -v "$OUT:/out" "$IMAGE" "$@" >/dev/null || die "cannot start the $name container"
}
logs() { local n; for n in "${NAMES[@]}"; do echo "--- podman logs $n"; podman logs "$n" 2>&1 | tail -n 25; done; }

stage "containers: planner, perception, driver, sim (domain $DOMAIN, LiDAR 127.0.0.1:$LIDAR_PORT, CAN 127.0.0.1:$CAN_PORT)"
# The same flags as `kart up --sim --lockstep` (downstream first) and docker/compose.yaml.
start planner planner --mode fast --max-grid-age-s 2.0
start perception perception --max-cloud-age-s 2.0
start driver driver --lidar-bind "127.0.0.1:$LIDAR_PORT" --can "udp://127.0.0.1:$CAN_PORT" \
  --watchdog-timeout-s 2.0 --max-command-age-s 2.0
start sim sim --lidar-to "127.0.0.1:$LIDAR_PORT" --can-bind "127.0.0.1:$CAN_PORT" --laps 1 --lockstep --mode fast \
  --report /out/report.json --plot /out/lap.png --timeout-s "$LAP_TIMEOUT_S"
SIM=${NAMES[3]}

# The simulator ends the run itself (the lap, or its own wall-clock limit); the outer limit covers a hung container.
sim_code=$(timeout $(( LAP_TIMEOUT_S + 60 )) podman wait "$SIM") || { logs; die "the simulator did not finish"; }
stage "the simulator exited with $sim_code"
echo "--- podman logs $SIM"
podman logs "$SIM" 2>&1 | tail -n 12
[ "$sim_code" = 0 ] || { logs; die "the simulator exited with $sim_code"; }

# --- 4. the verdict -----------------------------------------------------------------------------------------------
for n in "${NAMES[@]:0:3}"; do
  [ "$(podman inspect -f '{{.State.Running}}' "$n")" = true ] || { logs; die "$n died during the lap"; }
done
for n in "${NAMES[@]:0:3}"; do
  podman stop -t 10 "$n" >/dev/null || die "cannot stop $n"
  code=$(podman inspect -f '{{.State.ExitCode}}' "$n")
  # 0: the participant's own clean shutdown on SIGTERM; 143: killed by SIGTERM (also clean).
  [ "$code" = 0 ] || [ "$code" = 143 ] || { logs; die "$n exited with $code on SIGTERM"; }
done

REPORT=$OUT/report.json
[ -s "$REPORT" ] || { logs; die "no report in the mounted folder ($REPORT)"; }
cat "$REPORT"
# A top-level member of the report as text (JSON true/false as written, an array as "a, b").
field() {
  python3 -c 'import json, sys
v = json.load(open(sys.argv[1])).get(sys.argv[2])
print(json.dumps(v) if isinstance(v, bool) else ", ".join(map(str, v)) if isinstance(v, list) else "" if v is None else v)' \
    "$REPORT" "$1"
}
[ "$(field result)" = completed ] || die "result is '$(field result)', not completed"
[ "$(field laps_completed)" = 1 ] || die "laps_completed is '$(field laps_completed)', not 1"
[ "$(field cone_hits)" = 0 ] || die "cone_hits is '$(field cone_hits)', not 0"
[ "$(field off_track)" = false ] || die "off_track is '$(field off_track)'"
[ "$(head -c 8 "$OUT/lap.png" | od -An -tx1 | tr -d ' \n')" = 89504e470d0a1a0a ] || die "no PNG picture at $OUT/lap.png"
lap_s=$(field lap_times_s)
stage "lap $lap_s s, $(field avg_speed_mps) m/s, no cone hit; report and picture in $OUT"
echo "KART-CONTAINER-TEST: PASS"
