why: 'stage with an unknown name'
argv: [stage, tabel, '{samples}/seed_world.ply', -o, '{out}/s.ply']
exit: 2
stderr: 'unknown stage ''tabel''; valid: load'
