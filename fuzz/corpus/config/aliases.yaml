seed: 3
gripper: &g {max_opening: 0.08, friction: 5e-1}
table: {<<: {iterations: 50}, distance_threshold: 1E-2}
crop: {z_min: -2, z_max: .5}
hull: {backend: pcl, radius: 0.01}
