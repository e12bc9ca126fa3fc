why: '--set without a value'
argv: [detect, '{samples}/seed_world.ply', -o, '{out}/x.json', --set, table.distance_threshold]
exit: 2
stderr: '--set ''table\.distance_threshold'': expected stage\.option=value'
