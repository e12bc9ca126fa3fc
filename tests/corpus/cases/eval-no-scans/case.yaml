why: 'eval on a folder without scans'
argv: [eval, '{case}/empty', -o, '{out}/ev']
exit: 1
stderr: 'empty: no \.ply or \.pcd scan'
