why: '--set with a value out of range'
argv: [detect, '{samples}/seed_world.ply', -o, '{out}/x.json', --set, table.distance_threshold=-0.01]
exit: 2
stderr: '''distance_threshold'' must be a float in \(0, inf\); got -0\.01'
