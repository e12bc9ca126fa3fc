why: 'a stage file whose header document says n_points: "lots"'
argv: [stage, cluster, '{case}/table.ply', -o, '{out}/next.ply']
exit: 1
stderr: "table\\.ply: its header.s document: not a valid topgrasp.grasps document: n_points: 'lots' is not of type 'integer'"
