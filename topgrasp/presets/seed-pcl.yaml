# The report's PCL implementation, with its parameter values
# (docs/references.md: the report's section III.B).
seed: 0
crop: {z_min: 0.0, z_max: 1.0}          # distance filter: keep 0 <= z <= 1 m
denoise: {enabled: false}
downsample: {enabled: false}
table: {distance_threshold: 0.01, planes: 1}  # SAC-RANSAC plane, 1 cm: the largest plane
cluster: {tolerance: 0.02, min_points: 100, max_points: 25000, max_height: null, crease_angle: null,
          footprint_split: false, colour_split: false, feet: false, floors: false,
          on_table: false}
top_surface: {threshold: 0.001, band: 0.003, search_depth: null, max_tilt_deg: 90}
hull: {backend: pcl, radius: 0.1}       # PCL ConcaveHull, alpha = max circumradius 0.1 m
grasp: {method: seed, center: centroid, centroid: points, opposite: nearest_vertex}
quality: {centre_of_mass: points}
