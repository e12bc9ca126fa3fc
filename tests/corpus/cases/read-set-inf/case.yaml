why: '--set table.distance_threshold=.inf (passed, then an internal error at write)'
argv: [detect, '{samples}/seed_world.ply', -o, '{out}/x.json', --set, table.distance_threshold=.inf]
exit: 2
stderr: "stage 'table': 'distance_threshold' must be a float in \\(0, inf\\); got inf"
