# The VLP-16 LiDAR: decoding, revolution assembly and the UDP input (see include/kart/lidar/params.hpp).
# Angles are in degrees here, in the sensor's convention: clockwise seen from above, 0 = forward (+x), 90 = right.
lidar:
  model: VLP-16                      # taken from here; the packet's product byte is only checked
  min_range_m: 0.3                   # housing echoes and unreliable near-field returns
  max_range_m: 100.0                 # rated range of the VLP-16
  cut_azimuth_deg: 90.0              # revolution seam on the right side: the forward half is scanned last
  publish_partial_revolutions: false # drop the first, partial revolution after start-up or a gap
  udp:
    address: 0.0.0.0
    port: 2368                       # data packets
    position_port: 8308              # position packets (0: off)
    rcvbuf_bytes: 4194304            # 4 MiB requested; the kernel may grant less (see net.core.rmem_max)
