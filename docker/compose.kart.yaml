# The stack on a real kart, one container per participant: the driver takes the VLP-16 on its own port
# (0.0.0.0:2368, profiles/kart/lidar.yaml) and talks to the controllers over SocketCAN on can0.
#   docker compose -f docker/compose.kart.yaml up -d --build
#   docker compose -f docker/compose.kart.yaml run --rm request rearm     # the operator arms the kart
#   docker compose -f docker/compose.kart.yaml run --rm request stop      # ... and stops it
#   docker compose -f docker/compose.kart.yaml down                      # stops the participants (SIGTERM)
# The host brings can0 up before (e.g. `ip link set can0 up type can bitrate 500000`). A SocketCAN interface is a
# network device, so the host's network namespace is what the driver needs to see it: no device node, no extra
# capability (only a serial adapter run through slcand needs its /dev/tty* on the host). The driver starts latched;
# nothing moves until `request rearm`.
#
# Host network and IPC as in compose.yaml: with the host's network but not its IPC, Fast DDS chooses shared memory
# and the clouds never arrive. For a laptop on the kart's Ethernet to watch the topics, give every participant
# `--dds-profiles /usr/local/share/kart/profiles/dds/multi_host.xml --dds-interface eth0` in its command.

x-kart: &kart
  image: ${KART_IMAGE:-kart}
  network_mode: host
  ipc: host
  environment:
    KART_DOMAIN_ID: ${KART_DOMAIN_ID:-0}
  ulimits:
    nofile: {soft: 1024, hard: 1024}
    nproc: {soft: 4096, hard: 4096}

services:
  planner:
    <<: *kart
    build: {context: .., dockerfile: docker/Dockerfile}
    command: [planner, --mode, "${KART_MODE:-fast}"]
  perception:
    <<: *kart
    depends_on: [planner]
    command: [perception]
  driver:
    <<: *kart
    depends_on: [perception]
    command: [driver, --can, "socketcan:${KART_CAN_INTERFACE:-can0}"]
  # The operator's requests (`run --rm request rearm|stop`): in a profile of its own, so `up` does not start it.
  request:
    <<: *kart
    profiles: [operator]
    entrypoint: [kart, request]
    command: [rearm]
