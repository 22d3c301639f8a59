# The whole stack with the simulator, one container per participant, as `kart up --sim --lockstep` runs it
# (src/participants/up/up_cmd.cpp): the simulator plays the VLP-16 over UDP and the kart over CAN-over-UDP, on fixed
# ports of 127.0.0.1, and the three participants talk DDS with the single-host profile.
#   docker compose -f docker/compose.yaml up --build --abort-on-container-exit --exit-code-from sim
# The simulator stops after its laps and writes report.json and lap.png into $KART_OUTPUT_DIR (demo-output/);
# --abort-on-container-exit then stops the participants. Variables: KART_DOMAIN_ID (DDS domain, 0),
# KART_LAPS (1), KART_MODE (fast or paper), KART_SIM_LIDAR_PORT and KART_SIM_CAN_PORT (12368, 12369),
# KART_IMAGE (kart). docker/compose.kart.yaml runs the same participants on a real kart.
#
# Every container uses the host's network AND IPC namespaces. The single-host profile carries the large topics by
# Fast DDS data-sharing and shared memory, which work only between processes that share /dev/shm: with the host's
# network but not its IPC, Fast DDS sees one host, chooses shared memory and the samples never arrive, silently.
# The host network also keeps DDS and the simulator's UDP on the host's loopback, where the profiles restrict them.

x-kart: &kart
  image: ${KART_IMAGE:-kart}
  network_mode: host
  ipc: host
  environment:
    KART_DOMAIN_ID: ${KART_DOMAIN_ID:-0}
  # Explicit limits: podman with runc here refuses to start containers that inherit the host's.
  ulimits:
    nofile: {soft: 1024, hard: 1024}
    nproc: {soft: 4096, hard: 4096}

services:
  # Downstream first, as `kart up` starts them, so that nothing the driver publishes at start goes unread.
  # In lockstep the simulated kart waits for the stack, so the age limits are relaxed as `kart up --lockstep` does.
  planner:
    <<: *kart
    build: {context: .., dockerfile: docker/Dockerfile}
    command: [planner, --mode, "${KART_MODE:-fast}", --max-grid-age-s, "2.0"]
  perception:
    <<: *kart
    depends_on: [planner]
    command: [perception, --max-cloud-age-s, "2.0"]
  driver:
    <<: *kart
    depends_on: [perception]
    command: [driver, --lidar-bind, "127.0.0.1:${KART_SIM_LIDAR_PORT:-12368}",
              --can, "udp://127.0.0.1:${KART_SIM_CAN_PORT:-12369}",
              --watchdog-timeout-s, "2.0", --max-command-age-s, "2.0"]
  sim:
    <<: *kart
    depends_on: [driver]
    command: [sim, --lidar-to, "127.0.0.1:${KART_SIM_LIDAR_PORT:-12368}",
              --can-bind, "127.0.0.1:${KART_SIM_CAN_PORT:-12369}",
              --laps, "${KART_LAPS:-1}", --lockstep, --mode, "${KART_MODE:-fast}",
              --report, /out/report.json, --plot, /out/lap.png]
    volumes:
      - ${KART_OUTPUT_DIR:-../demo-output}:/out
