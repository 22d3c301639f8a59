# The driver's CAN side: bus, database, setpoint rate and the command watchdog (see include/kart/drive/supervisor.hpp and watchdog.hpp).
can:
  bus: "udp://127.0.0.1:47001?listen=47002"   # on the kart: socketcan:can0; the simulator listens on 47001
  dbc: can/kart.dbc                             # relative to the profiles folder
  send_rate_hz: 50.0                            # 20 ms frames, what the kart's controllers expect
  watchdog:
    timeout_s: 0.15              # longest gap between valid commands (planner at 10 Hz + margin)
    max_command_age_s: 0.25      # oldest source stamp accepted
    standstill_speed_mps: 0.05   # measured speed counted as stopped (re-arm)
    feedback_timeout_s: 0.5      # feedback older than this proves nothing
    rearm_min_commands: 3        # valid commands in a row before a re-arm is accepted
    hold_brake_fraction: 0.3     # brake held while latched
    sequence_modulus: 0          # 0: 32-bit sequences (DDS); 16 for the CAN rolling counter
    start_armed: false           # start latched: an explicit re-arm starts the run
  stop_path:                     # a controlled stop steers along the newest planned path (kart/control/stop_path.hpp)
    max_path_age_s: 0.5          # a path from an older cloud when the stop begins is not followed: steering held
    lookahead_gain_s: 0.5        # pursuit point 0.5 s of travel ahead,
    min_lookahead_m: 2.0         # at least 2 m
    max_lookahead_m: 6.0         # and at most 6 m
    odometry_history_s: 2.0      # feedback kept to place a path planned from an older cloud
