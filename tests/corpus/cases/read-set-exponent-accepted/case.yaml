why: '--set table.distance_threshold=5e-3 is the number 0.005 (a string before: exit 2)'
argv: [config, show, --set, table.distance_threshold=5e-3, --set, crop.z_max=1E1]
exit: 0
