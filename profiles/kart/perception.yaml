# Perception: ground removal, occupancy grid and cost blur (see include/kart/perception/params.hpp for the
# reason behind each value). Angles in degrees, converted where they are read.
perception:
  mode: fast                     # fast (default) or paper (the paper's reference pipeline)
  max_input_points: 500000       # larger clouds are decimated evenly and the grid marked degraded
  min_points: 100                # fewer points in the region of interest: empty grid
  roi:                           # base frame
    z_min_m: -1.5
    z_max_m: 2.5
    self_x_min_m: -0.4           # the kart itself
    self_x_max_m: 1.6
    self_y_half_m: 0.7
  isolation:                     # fast path, rain and dust: obstacle returns count in runs along their ring,
    enabled: true                #   each within base_m + per_m * range of the next
    base_m: 0.1
    per_m: 0.007
    both_within_m: 4.5           # nearer than this a run needs 3 returns (a 5 cm cone top still has 3), further 2
  ground:
    max_iterations: 100          # PCL RANSAC (paper mode)
    distance_threshold_m: 0.05
    axis_tolerance_deg: 10.0
    min_inliers: 200
    max_height_error_m: 0.3        # the plane must pass this close to the base origin (on the ground)
    fast_sample_points: 512
    fast_iterations: 24
    fast_candidate_band_m: 0.5
    fast_refine_passes: 2
    find_mount_after_frames: 3     # ground not where T_base_lidar puts it this many frames: find it, take the mount
    mount_tilt_report_deg: 2.0     # a plane tilted this much, the same way for mount_tilt_frames: a mount error
    mount_tilt_frames: 50
    local:                         # fast path: the ground per 15 deg sector and 3 m zone where one plane does not
      enabled: true                #   hold it (a crest, a dip, the kart pitching on bumps within a revolution)
      sectors: 24
      zone_m: 3.0
      zones: 8
      band_m: 0.4                  # a bin's ground within this of its inner neighbour's
      max_step_m: 0.15             #   and its height at most this far from it
      min_points: 40
      prior_width_m: 2.0           # a slope only where the points spread this far (else the inner one)
      max_slope_change: 0.15
  grid:                          # centred on the LiDAR; rows forward, columns to the right
    length_m: 40.1               # 401 rows: an odd count puts the LiDAR in the centre row, 20 m of look-ahead
    width_m: 20.1                # 201 columns
    resolution_m: 0.1
    max_obstacle_height_m: 1.5
  memory:                        # obstacles carried by odometry: the blind zone round the LiDAR, and a local map
    enabled: true
    lowest_beam_deg: -15.0       # VLP-16's lowest laser
    min_obstacle_height_m: 0.3   # a kart cone's top: 0.75 m up, it is under the beams within 1.7 m
    margin_m: 0.3
    max_gap_revolutions: 5       # a longer gap between clouds (or no odometry) starts the memory afresh
    keep_revolutions: 30         # the local map: obstacles anywhere in the grid for 3 s after last seen
    confirm_revolutions: 10      # seen in one revolution only: kept this long (ground on a slope, rain, dust)
    register_scan: true          # align the carried map with each revolution (ICP), so odometry errors do not add up
    register_gate_m: 0.5         # a remembered point matches the nearest occupied cell this close
    register_iterations: 3
    register_min_matches: 15
    register_max_shift_m: 0.6    # a larger correction is not trusted: the odometry alone
    register_max_turn_deg: 4.0
  blur:
    sigma_m: 1.0                 # paper mode, and fast mode without auto_tune
    auto_tune: true
    cell_peak_cost: 100.0
    cone_normalize: true         # every cone weighs about the same, near or far (fast mode)
    cone_radius_m: 0.3
    width_gain: 0.12             # sigma across = 0.12 * track width: thin walls, a wide valley floor
    spacing_gain: 0.45           # sigma along >= cone spacing / 2.2
    sigma_min_m: 0.3
    sigma_max_m: 2.5
    default_track_width_m: 6.0
    default_cone_spacing_m: 2.0
    track_width_min_m: 2.0
    track_width_max_m: 12.0
    cone_spacing_min_m: 0.8
    cone_spacing_max_m: 8.0
    window_m: 10.0
    smoothing: 0.3
    max_cone_area_m2: 0.5
    cone_merge_distance_m: 0.5
    max_downsample: 4
    valley_cost: 20            # a wide, low blur keeps the valley floor sloping to the middle between thin walls
    valley_gain: 0.25            # its sigma = 0.25 * track width
    link_cones: true             # join neighbouring cones of a boundary before the blur (walls across the rows)
    link_spacing_gain: 1.5       # a link is shorter than 1.5 x the cone spacing,
    link_width_fraction: 0.85    # than 0.85 x the track width (never across the track)
    link_max_m: 4.0              # and than 4 m
    link_pair_max_m: 5.5         # and a cone to the two on nearly opposite sides of it (its boundary's
    link_pair_min_angle_deg: 120 # neighbours) within 5.5 m, the largest Formula Student spacing with a margin
    link_cost: 100               # a link tops the middle of its gap up to this cost (no more than is missing);
                                 #   with the footprint guard all of the blur stops at 99, and 100 is only a
                                 #   cone's cells and the one-cell line joining two cones of a boundary
