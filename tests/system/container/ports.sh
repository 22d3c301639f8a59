# shellcheck shell=bash
# UDP ports on 127.0.0.1 for the simulator's LiDAR packets and CAN-over-UDP bus, as `kart up` picks them (sourced by
# run_container_test.sh and run_docker_test.sh).
#   free_udp_port        prints a port in 20000-49999 that no socket has bound (/proc/net/udp and udp6)
#   pick_sim_ports       sets LIDAR_PORT and CAN_PORT, two different free ports
free_udp_port() {
  local port hex
  while :; do
    port=$(( 20000 + RANDOM % 30000 ))
    hex=$(printf '%04X' "$port")
    grep -q ":$hex " /proc/net/udp /proc/net/udp6 2>/dev/null || { echo "$port"; return; }
  done
}
pick_sim_ports() {
  LIDAR_PORT=$(free_udp_port)
  CAN_PORT=$(free_udp_port)
  [ "$CAN_PORT" != "$LIDAR_PORT" ] || CAN_PORT=$(( LIDAR_PORT + 1 ))
}
