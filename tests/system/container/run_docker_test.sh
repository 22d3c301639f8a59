#!/bin/bash
# The Docker test: the README's Docker commands with Docker's own engine (Debian's docker.io 20.10 and
# docker-compose 1.29), beside container_lap, which builds the image with podman. Runs after container_lap.
#   run_docker_test.sh SRC WORKDIR
# Steps:
#   1. a dockerd of its own: --data-root, config and key file under WORKDIR/docker, the unix socket, pid file and
#      --exec-root under a short /run/kart-dockerd.<hash of that folder> (socket paths are limited to 107 bytes), with --iptables=false --ip-forward=false --ip-masq=false --bridge=none, so that it never
#      touches a system docker, the firewall or the host's sysctls; waits for it by polling `docker info` (bounded);
#   2. container_lap's podman image (and the debian:bookworm base it was built on) into this dockerd:
#      `podman save | docker load`, tagged `kart`;
#   3. the lap: `docker-compose -f docker/compose.yaml up --no-build --abort-on-container-exit --exit-code-from sim`
#      with the report in WORKDIR/out: one lap completed, no cone hit, not off track, and the three participants
#      stopped cleanly (exit 0 or 143) when compose stopped them;
#   4. `docker build -f docker/Dockerfile -t kart .` from SRC, the README's command, with Docker's BuildKit: the whole
#      Dockerfile, both stages (the build packages and the runtime packages installed by apt in the image, cmake,
#      the `kart` target built and linked, the `ldd` and `kart --help` checks). Two differences from the README's
#      line, both forced by this machine and said here: DOCKER_BUILDKIT=1 (docker 20.10's default legacy builder
#      cannot build the Dockerfile at all: "the --mount option requires BuildKit"), and --network host (this dockerd
#      has no bridge, so BuildKit's default network does not exist: "network bridge not found").
#      What makes it affordable: before it, a seed build copies podman's ccache (the Dockerfile's `/ccache` cache
#      mount as container_lap left it, /var/tmp/buildah-cache/ccache) into BuildKit's `/ccache` cache mount, so the
#      compile steps are ccache hits of the identical compile podman just did (same base image, packages, sources,
#      /src/build); the hit rate is printed. The legacy builder's --cache-from cannot reuse the podman image's
#      layers (it refuses `RUN --mount`), and BuildKit's needs cache metadata a podman image does not carry, so the
#      apt steps really run. The dockerd's data root stays in WORKDIR (like podman's store): a later run reuses
#      BuildKit's layers. KART_DOCKER_CCACHE_SEED=none builds without the seed: a cold compile, not measured in
#      Docker; podman's cold compile of the same step took 13 min here.
#   5. `docker-compose -f docker/compose.kart.yaml up -d --no-build` with the image just built: planner and
#      perception must be up. The driver's `socketcan:${KART_CAN_INTERFACE:-can0}`: where that CAN interface exists
#      the driver must be up and waiting. Where it does not (this machine: no can0, and no AF_CAN in the kernel) the
#      driver exits 1 at once, naming the interface and the fix; the test checks that, then runs the same compose
#      service with the UDP CAN backend (`docker-compose run -d --no-deps driver driver --can udp://127.0.0.1:PORT`;
#      the compose file takes an interface name, not a URI) and checks that it is up and waiting for its LiDAR
#      (0.0.0.0:2368) and CAN, and that `run --rm request stop` (the README's operator command) reaches it.
#   6. everything down; the containers are removed and the dockerd stopped on every exit path.
# Measured here (2 cores, shared with another engineer's builds), one lap each time:
#   from nothing (empty WORKDIR; podman's image and ccache from container_lap): 468 s and 362 s (under ctest). Of it
#     the docker build 390 s / 315 s: apt of the build packages 320 s / 269 s, of the runtime packages 78 s / 60 s
#     beside it, cmake + ninja 63 s / 42 s with all 96 compiles ccache hits (fastddsgen and the link are real);
#     the lap in containers 15 s, the rest under 40 s;
#   nothing changed: 43 s (the build 1 s, every step CACHED);
#   sources changed (another engineer's edits, so COPY . . reran): 237 s and 82 s, the build 185 s and 39 s, nearly
#     all of it fastddsgen regenerating the IDL types in the fresh build folder (Java, up to 8 s an IDL file loaded).
# For comparison, container_lap from nothing took 25 min here (2 min debootstrap, 23 min podman build and lap).
# WORKDIR keeps the dockerd's data root (5.5 GB: the images and BuildKit's cache, bounded to 8 GB). Outside WORKDIR
# the dockerd only creates the empty folders /run/docker/plugins, /run/containerd/s and /opt/containerd/{bin,lib}.
# Prints "KART-DOCKER-TEST: PASS" and exits 0, "FAIL: ..." and exits 1; exits 77 (ctest's skip code, through
# tests/support/skip.sh) when root, docker.io, docker-compose, podman or the podman image are missing.
# Environment: KART_DOMAIN_ID (56), KART_CONTAINER_IMAGE (localhost/kart-system-test:latest, container_lap's),
# KART_DOCKER_LAP_TIMEOUT_S (600), KART_DOCKER_CCACHE_SEED (podman's ccache folder, or none).
set -u
SRC=${1:?usage: run_docker_test.sh SRC WORKDIR}
WORK=${2:?usage: run_docker_test.sh SRC WORKDIR}
PODMAN_IMAGE=${KART_CONTAINER_IMAGE:-localhost/kart-system-test:latest}
BASE_IMAGE=docker.io/library/debian:bookworm
DOMAIN=${KART_DOMAIN_ID:-56}
LAP_TIMEOUT_S=${KART_DOCKER_LAP_TIMEOUT_S:-600}
CCACHE_SEED=${KART_DOCKER_CCACHE_SEED:-/var/tmp/buildah-cache/ccache}
# Debian's client, not whatever `docker` comes first in PATH (/usr/local/bin/docker here is another, newer one).
DOCKER=/usr/bin/docker

# shellcheck source-path=SCRIPTDIR source=../../support/skip.sh
source "$(dirname "${BASH_SOURCE[0]}")/../../support/skip.sh"
# shellcheck source=ports.sh
source "$(dirname "${BASH_SOURCE[0]}")/ports.sh"
skip() { kart_skip container_docker "$* (scripts/test installs docker.io docker-compose podman; the test needs root)"; }
die() { echo "FAIL: $*"; exit 1; }
t_start=$(date +%s)
stage() { echo "== [$(( $(date +%s) - t_start )) s] $*"; }

[ "$(id -u)" -eq 0 ] || skip "needs root (its own dockerd)"
DOCKERD=$(command -v dockerd) || skip "dockerd not found (Debian's docker.io)"
[ -x "$DOCKER" ] || skip "$DOCKER not found (Debian's docker.io)"
command -v containerd >/dev/null || skip "containerd not found (docker.io depends on it)"
COMPOSE=$(command -v docker-compose) || skip "docker-compose not found"
command -v podman >/dev/null || skip "podman not found"
podman image exists "$PODMAN_IMAGE" || skip "no podman image $PODMAN_IMAGE (container_lap builds it)"
command -v python3 >/dev/null || skip "python3 not found (reads the report)"
[ -r "$SRC/docker/Dockerfile" ] || die "no $SRC/docker/Dockerfile"
mkdir -p "$WORK" || die "cannot create $WORK"
WORK=$(cd "$WORK" && pwd)

# --- 1. the dockerd ---------------------------------------------------------------------------------------------
D=$WORK/docker
# The sockets (the dockerd's, and containerd's under the exec root) live under a short folder of their own: a unix
# socket path has at most 107 bytes, and the build tree may be anywhere. Its name follows from D, so the daemons of
# a run killed outright are found again by the next run.
R=/run/kart-dockerd.$(printf '%s' "$D" | sha1sum | cut -c1-12)
SOCK=$R/docker.sock
mkdir -p "$D/data" "$D/cli" "$D/bin" "$R/exec" || die "cannot create $D and $R"
# The daemon's trust key goes here rather than into /etc/docker (there is no command-line flag for it).
printf '{"deprecated-key-path": "%s/key.json"}\n' "$D" > "$D/daemon.json"
# Whatever runs `docker` (docker-compose's one-off containers) gets Debian's client, and talks to this dockerd only.
ln -sf "$DOCKER" "$D/bin/docker"
export PATH="$D/bin:$PATH" DOCKER_HOST="unix://$SOCK" DOCKER_CONFIG=$D/cli COMPOSE_INTERACTIVE_NO_CLI=1
unset DOCKER_CONTEXT DOCKER_TLS_VERIFY DOCKER_CERT_PATH COMPOSE_FILE COMPOSE_PROJECT_NAME
export DOCKER_BUILDKIT=1
dk() { "$DOCKER" "$@"; }

# The dockerd and its containerd of a run killed outright (ctest's timeout): only ours, known by the pid files
# under our own exec root, checked against the process's command line.
ours() {  # pid file
  local pid
  pid=$(cat "$1" 2>/dev/null) && [ -n "$pid" ] && grep -qF "$R" "/proc/$pid/cmdline" 2>/dev/null && echo "$pid"
}
stop_pid() {  # pid, seconds
  local pid=$1 i
  kill -TERM "$pid" 2>/dev/null || return 0
  for (( i = 0; i < $2 * 5; i++ )); do kill -0 "$pid" 2>/dev/null || return 0; sleep 0.2; done
  echo "   $pid did not stop in $2 s: SIGKILL"
  kill -KILL "$pid" 2>/dev/null
}
stop_dockerd() {
  local pid
  pid=$(ours "$R/docker.pid") && stop_pid "$pid" 30
  pid=$(ours "$R/exec/containerd/containerd.pid") && stop_pid "$pid" 10
  # What a stopped dockerd leaves mounted under its folders (its network namespace, exec/netns/default, always).
  awk -v d="$D/" -v r="$R/" 'index($2, d) == 1 || index($2, r) == 1 { print $2 }' /proc/self/mounts | sort -r |
    while read -r m; do umount "$m" 2>/dev/null; done
  return 0
}
stop_dockerd

DOCKERD_PID=
compose() { (cd "$SRC" && "$COMPOSE" "$@"); }
cleanup() {
  if [ -n "$DOCKERD_PID" ] && kill -0 "$DOCKERD_PID" 2>/dev/null; then
    compose -f docker/compose.kart.yaml down -t 5 >/dev/null 2>&1
    compose -f docker/compose.yaml down -t 5 >/dev/null 2>&1
    local left
    left=$(dk ps -aq 2>/dev/null)
    # shellcheck disable=SC2086
    [ -z "$left" ] || dk rm -f $left >/dev/null 2>&1
  fi
  stop_dockerd
  # Sockets and pid files only (the data root stays in WORKDIR); nothing is mounted there any more.
  awk -v r="$R/" 'index($2, r) == 1 { found = 1 } END { exit !found }' /proc/self/mounts || rm -rf "$R"
}
trap cleanup EXIT
trap 'exit 1' INT TERM HUP

stage "dockerd $($DOCKER --version | sed 's/^Docker version //'), data root $D/data (log: $D/dockerd.log)"
"$DOCKERD" --data-root "$D/data" --exec-root "$R/exec" -H "unix://$SOCK" --pidfile "$R/docker.pid" \
  --config-file "$D/daemon.json" --iptables=false --ip-forward=false --ip-masq=false --bridge=none \
  > "$D/dockerd.log" 2>&1 &
DOCKERD_PID=$!
for (( i = 0; i < 150; i++ )); do
  dk info > /dev/null 2>&1 && break
  kill -0 "$DOCKERD_PID" 2>/dev/null || { tail -n 20 "$D/dockerd.log"; die "dockerd exited at start"; }
  sleep 0.2
done
dk info > /dev/null 2>&1 || { tail -n 20 "$D/dockerd.log"; die "dockerd did not answer within 30 s"; }
dk info --format '   storage {{.Driver}}, cgroup v{{.CgroupVersion}}, runtime {{.DefaultRuntime}}, {{.NCPU}} CPUs'
# Containers of a run killed outright are still here (stopped): they go now.
stale=$(dk ps -aq)
# shellcheck disable=SC2086
[ -z "$stale" ] || dk rm -f $stale > /dev/null

# --- 2. container_lap's image, moved over from podman -------------------------------------------------------------
move_image() {  # podman image: loaded only when this dockerd does not have that image id already
  local id
  id=$(podman image inspect -f '{{.Id}}' "$1") || die "podman has no $1"
  if [ "$(dk image inspect -f '{{.Id}}' "$1" 2>/dev/null)" = "sha256:$id" ]; then
    echo "   $1 (${id:0:12}) is in the dockerd already"
  else
    podman save "$1" | dk load > "$D/load.log" 2>&1 || { cat "$D/load.log"; die "podman save $1 | docker load failed"; }
    [ "$(dk image inspect -f '{{.Id}}' "$1" 2>/dev/null)" = "sha256:$id" ] ||
      die "docker load did not give $1 as ${id:0:12}"
    echo "   $1 (${id:0:12}) loaded from podman"
  fi
}
stage "podman save | docker load: $PODMAN_IMAGE and its base $BASE_IMAGE"
move_image "$PODMAN_IMAGE"
# The base the Dockerfile names (FROM debian:bookworm): BuildKit takes it from the local store, no registry.
move_image "$BASE_IMAGE"
dk tag "$PODMAN_IMAGE" kart || die "docker tag $PODMAN_IMAGE kart failed"

# --- 3. the lap: docker/compose.yaml --------------------------------------------------------------------------
pick_sim_ports
OUT=$WORK/out
rm -rf "$OUT"; mkdir -p "$OUT" || die "cannot create $OUT"
export KART_DOMAIN_ID=$DOMAIN KART_OUTPUT_DIR=$OUT KART_SIM_LIDAR_PORT=$LIDAR_PORT KART_SIM_CAN_PORT=$CAN_PORT
export KART_LAPS=1 KART_MODE=fast KART_IMAGE=kart

stage "docker-compose -f docker/compose.yaml up --no-build --abort-on-container-exit --exit-code-from sim" \
  "(image kart = $PODMAN_IMAGE, domain $DOMAIN; log: $WORK/compose-lap.log)"
# The simulator ends the run itself (after its lap, or at its own limits); the outer limit covers a hung container.
(cd "$SRC" && timeout -k 30 $(( LAP_TIMEOUT_S + 120 )) "$COMPOSE" -f docker/compose.yaml \
   up --no-build --abort-on-container-exit --exit-code-from sim) > "$WORK/compose-lap.log" 2>&1
lap_code=$?
stage "docker-compose up exited with $lap_code"
tail -n 15 "$WORK/compose-lap.log" | sed 's/^/   /'
if [ "$lap_code" != 0 ]; then
  tail -n 60 "$WORK/compose-lap.log"
  [ ! -s "$OUT/report.json" ] || cat "$OUT/report.json"
  # The simulator's exit code: 3 stopped, 4 a limit, 5 off track, 6 cone hits (kart sim --help); 124: the outer limit.
  die "docker-compose up (the lap) exited with $lap_code"
fi
for s in planner perception driver; do
  id=$(compose -f docker/compose.yaml ps -q "$s")
  [ -n "$id" ] || die "no $s container after the lap"
  code=$(dk inspect -f '{{.State.ExitCode}}' "$id")
  # 0: the participant's own clean shutdown on SIGTERM; 143: killed by SIGTERM (also clean).
  [ "$code" = 0 ] || [ "$code" = 143 ] ||
    { dk logs --tail 30 "$id"; die "$s exited with $code when compose stopped it"; }
done
compose -f docker/compose.yaml down -t 5 > /dev/null 2>&1 || die "docker-compose -f docker/compose.yaml down failed"

REPORT=$OUT/report.json
[ -s "$REPORT" ] || die "no report in KART_OUTPUT_DIR ($REPORT)"
verdict=$(python3 -c '
import json, sys
r = json.load(open(sys.argv[1]))
bad = []
if r.get("result") != "completed": bad.append("result is %r, not completed" % r.get("result"))
if r.get("laps_completed") != 1: bad.append("laps_completed is %r, not 1" % r.get("laps_completed"))
if r.get("cone_hits") != 0: bad.append("cone_hits is %r, not 0" % r.get("cone_hits"))
if r.get("off_track") is not False: bad.append("off_track is %r" % r.get("off_track"))
if bad: print("; ".join(bad)); sys.exit(1)
print("lap %s s, %.2f m/s, no cone hit, on track" % (r["lap_times_s"][0], r["avg_speed_mps"]))
' "$REPORT" 2>&1) || { cat "$REPORT"; die "the report: $verdict"; }
[ "$(head -c 8 "$OUT/lap.png" | od -An -tx1 | tr -d ' \n')" = 89504e470d0a1a0a ] || die "no PNG picture at $OUT/lap.png"
stage "the lap in four Docker containers: $verdict"

# --- 4. docker build, the README's command -----------------------------------------------------------------------
if [ "$CCACHE_SEED" != none ] && [ -d "$CCACHE_SEED" ]; then
  # The seed's context is podman's ccache folder; the copy goes into the cache mount the Dockerfile names. ccache's
  # counters are zeroed, so that the build's "Hits" line counts its own compiles only.
  stage "seed BuildKit's /ccache cache mount with podman's ccache ($CCACHE_SEED, $(du -sh "$CCACHE_SEED" | cut -f1))"
  cat > "$D/seed.Dockerfile" <<'EOF'
FROM debian:bookworm
RUN --mount=type=cache,target=/ccache --mount=type=bind,source=.,target=/seed \
    cp -a /seed/. /ccache/ && find /ccache -name stats -delete
EOF
  dk build --network host --progress plain -f "$D/seed.Dockerfile" "$CCACHE_SEED" > "$D/seed.log" 2>&1 ||
    { tail -n 30 "$D/seed.log"; die "the ccache seed build failed (log: $D/seed.log)"; }
elif [ "$CCACHE_SEED" != none ]; then
  echo "   no podman ccache at $CCACHE_SEED: the build compiles everything (tens of minutes)"
fi
stage "docker build -f docker/Dockerfile -t kart . (BuildKit, --network host; log: $WORK/docker-build.log)"
b_start=$(date +%s)
if ! (cd "$SRC" && dk build --network host --progress plain -f docker/Dockerfile -t kart .) \
     > "$WORK/docker-build.log" 2>&1; then
  tail -n 40 "$WORK/docker-build.log"
  die "docker build failed (log: $WORK/docker-build.log)"
fi
KART_ID=$(dk image inspect -f '{{.Id}}' kart)
[ "$KART_ID" != "sha256:$(podman image inspect -f '{{.Id}}' "$PODMAN_IMAGE")" ] ||
  die "docker build left kart as the podman image"
# Each step with its time (or CACHED), and ccache's hits: how many compiles came from the cache.
awk '/^#[0-9]+ \[/ { n = $1; if (!(n in title)) { title[n] = substr($0, length(n) + 2, 90); order[++k] = n } }
     /^#[0-9]+ CACHED$/ { t[$1] = "cached" }
     /^#[0-9]+ DONE / { t[$1] = $3 }
     /Hits:/ { hits = $0; sub(/^#[0-9]+ [0-9.]+ +/, "", hits) }
     END { for (i = 1; i <= k; i++) if (title[order[i]] !~ /^\[internal\]/)
             printf "   %-90s %s\n", title[order[i]], t[order[i]]
           if (hits != "") print "   ccache " hits }' "$WORK/docker-build.log"
stage "docker build took $(( $(date +%s) - b_start )) s; kart is ${KART_ID:7:12}," \
  "$(( $(dk image inspect -f '{{.Size}}' kart) / 1000000 )) MB (podman's: $(( $(dk image inspect -f '{{.Size}}' \
  "$PODMAN_IMAGE") / 1000000 )) MB)"
# The images this build and the loads replaced stay behind untagged; the build cache is not an image, it stays,
# within a bound (least recently used first: the current layers and the ccache mount were just used).
dk image prune -f > /dev/null 2>&1
dk builder prune -f --keep-storage 8GB > /dev/null 2>&1

# --- 5. on a kart: docker/compose.kart.yaml ----------------------------------------------------------------------
CAN_IF=${KART_CAN_INTERFACE:-can0}
# The driver takes the VLP-16 on 0.0.0.0:2368 (profiles/kart/lidar.yaml): nobody else may hold that port.
! grep -q ':0940 ' /proc/net/udp /proc/net/udp6 2>/dev/null ||
  die "UDP port 2368 is taken on this host: the kart compose file's driver binds 0.0.0.0:2368"
stage "docker-compose -f docker/compose.kart.yaml up -d --no-build (image kart = the docker build's; CAN $CAN_IF)"
compose -f docker/compose.kart.yaml up -d --no-build > "$WORK/compose-kart.log" 2>&1 ||
  { cat "$WORK/compose-kart.log"; die "docker-compose -f docker/compose.kart.yaml up -d failed"; }
kart_id() { compose -f docker/compose.kart.yaml ps -q "$1"; }
# Waits (bounded) until the container's log has the line; fails if it stops first.
wait_log() {  # container, seconds, extended regex, what
  local i
  for (( i = 0; i < $2 * 5; i++ )); do
    dk logs "$1" 2>&1 | grep -Eq "$3" && return 0
    [ "$(dk inspect -f '{{.State.Running}}' "$1" 2>/dev/null)" = true ] || break
    sleep 0.2
  done
  dk logs "$1" 2>&1 | grep -Eq "$3" && return 0
  dk logs --tail 30 "$1"
  die "$4"
}
running() { [ "$(dk inspect -f '{{.State.Running}}' "$1" 2>/dev/null)" = true ]; }
for s in planner perception; do
  id=$(kart_id "$s")
  if [ -z "$id" ] || ! running "$id"; then dk logs --tail 30 "$id" 2>&1; die "the kart's $s is not running"; fi
done
DRIVER=$(kart_id driver)
[ -n "$DRIVER" ] || die "no driver container"
# Up and waiting: the LiDAR socket bound, the CAN bus open, latched until an operator re-arms it, and running.
waiting() {  # container, CAN URI
  wait_log "$1" 20 "LiDAR: .* on 0\.0\.0\.0:2368" "the driver did not bind its LiDAR port 0.0.0.0:2368"
  wait_log "$1" 20 "CAN: $2, .*starts latched" "the driver did not open its CAN bus $2"
  running "$1" || { dk logs --tail 30 "$1"; die "the driver stopped after starting"; }
  dk logs "$1" 2>&1 | grep -E 'LiDAR: |CAN: ' | sed 's/^/   driver: /'
}
if [ -e "/sys/class/net/$CAN_IF" ]; then
  waiting "$DRIVER" "socketcan:$CAN_IF"
  DRIVER_SVC=$DRIVER
  stage "the kart's driver is up on socketcan:$CAN_IF and waiting for its LiDAR and CAN"
else
  # Where the interface does not exist the driver must not pretend: it exits 1 at once, naming it and the fix.
  for (( i = 0; i < 100; i++ )); do running "$DRIVER" || break; sleep 0.2; done
  running "$DRIVER" && { dk logs --tail 30 "$DRIVER"; die "the driver runs without $CAN_IF"; }
  code=$(dk inspect -f '{{.State.ExitCode}}' "$DRIVER")
  why=$(dk logs "$DRIVER" 2>&1 | grep -E "socketcan:$CAN_IF: no network interface named '$CAN_IF'" | head -n 1)
  if [ "$code" != 1 ] || [ -z "$why" ]; then
    dk logs --tail 30 "$DRIVER"
    die "without $CAN_IF the driver exited $code without saying that $CAN_IF is missing"
  fi
  echo "   driver (exit $code): $why" | cut -c1-400
  # The same compose service (image, host network and IPC, limits, domain), on the UDP CAN backend.
  CAN_UDP=udp://127.0.0.1:$(free_udp_port)
  stage "no $CAN_IF here: docker-compose -f docker/compose.kart.yaml run -d --no-deps driver driver --can $CAN_UDP"
  compose -f docker/compose.kart.yaml rm -fs driver > /dev/null 2>&1
  DRIVER_SVC=$(compose -f docker/compose.kart.yaml run -d --no-deps driver driver --can "$CAN_UDP" 2>"$D/run.log" |
               tail -n 1)
  [ -n "$DRIVER_SVC" ] || { cat "$D/run.log"; die "docker-compose run driver failed"; }
  waiting "$DRIVER_SVC" "$CAN_UDP"
  stage "the kart's driver is up on $CAN_UDP and waiting for its LiDAR and CAN"
fi
# The operator's command from the README reaches the driver over DDS, from a container of its own.
stage "docker-compose -f docker/compose.kart.yaml run --rm request stop"
req=$(compose -f docker/compose.kart.yaml run --rm -T request stop 2>&1) ||
  { echo "$req"; die "docker-compose run --rm request stop failed"; }
echo "$req" | tail -n 2 | sed 's/^/   request: /'
wait_log "$DRIVER_SVC" 10 "stop requested by kart request" "the driver did not log the operator's stop"

# --- 6. down -----------------------------------------------------------------------------------------------------
dk stop -t 10 "$DRIVER_SVC" > /dev/null || die "cannot stop the driver"
code=$(dk inspect -f '{{.State.ExitCode}}' "$DRIVER_SVC")
[ "$code" = 0 ] || [ "$code" = 143 ] || { dk logs --tail 30 "$DRIVER_SVC"; die "the driver exited $code on SIGTERM"; }
compose -f docker/compose.kart.yaml down -t 10 > /dev/null 2>&1 ||
  die "docker-compose -f docker/compose.kart.yaml down failed"
[ -z "$(dk ps -aq)" ] || { dk ps -a; die "containers left after down"; }
stage "all down; report and picture in $OUT"
echo "KART-DOCKER-TEST: PASS"
