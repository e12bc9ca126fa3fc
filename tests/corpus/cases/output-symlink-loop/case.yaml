why: '-o is a symlink loop: named, refused'
argv: [detect, '{samples}/seed_world.ply', -o, '{out}/a.json']
exit: 2
stderr: '--output .*/a\.json: it is a symlink loop$'
