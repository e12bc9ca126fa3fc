# What we recommend: the built-in defaults, every option listed.
# Regenerate with: topgrasp config show > configs/default.yaml
# (topgrasp stages show NAME explains each option.)
seed: 0
gripper:
  max_opening: 0.085
  min_opening: 0.0
  finger_width: 0.01
  finger_thickness: 0.02
  finger_length: 0.05
  hand_depth: 0.06
  friction: 0.5
robot:
  sensor_to_robot: null
sim:
  grip_force: 20.0
  approach: 0.05
  lift: 0.1
  shake_acceleration: 10.0
  shake_angular_acceleration: 40.0
  shake_frequency: 3.0
  held_motion: 0.02
  held_rotation_deg: 20.0
  pushed: 0.01
  pushed_deg: 10.0
  density: 400.0
  object_friction: 0.5
  timestep: 0.001
  finger_damping: 100.0
  noslip_iterations: 5
load:
  scale: 1.0
crop:
  z_min: 0.0
  z_max: 1.5
  max_distance: null
denoise:
  enabled: false
  neighbors: 20
  std_ratio: 2.0
downsample:
  enabled: true
  voxel_size: 0.003
table:
  distance_threshold: 0.01
  iterations: 1000
  min_fraction: 0.05
  planes: 4
cluster:
  tolerance: 0.015
  min_points: 100
  max_points: 25000
  min_height: 0.01
  max_height: 0.5
  crease_angle: 25.0
  crease_radius: 0.008
  min_share: 0.02
  footprint_split: true
  colour_split: true
  feet: true
  floors: true
  on_table: true
top_surface:
  threshold: 0.002
  band: 0.005
  search_depth: 0.02
  max_tilt_deg: 30.0
  iterations: 200
  min_points: 20
hull:
  backend: pcl
  radius: 0.006
  alpha: 0.006
  ratio: 0.3
grasp:
  method: antipodal
  top_k: 2
  min_width: 0.002
  directions: 36
  spacing: 0.004
  smoothing: 0.01
  depth: 0.02
  clearance: 0.002
  nms_distance: 0.01
  nms_angle_deg: 15.0
  center: auto
  centroid: points
  opposite: ray
quality:
  centre_of_mass: points
  cone_edges: 4
orientation:
  model: null
write:
  report: true
  graspnet: false
