why: 'two scenes with -o naming a file'
argv: [detect, '{samples}/seed_world.ply', '{samples}/clutter.ply', -o, '{out}/x.json']
exit: 2
stderr: 'with 2 scenes, --output must be a directory \(made if missing\)'
