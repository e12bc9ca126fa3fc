why: 'a stage file whose header document is 100k-deep JSON (RecursionError before)'
argv: [stage, cluster, '{case}/table.ply', -o, '{out}/next.ply']
exit: 1
stderr: "table\\.ply: its header.s document: JSON nested more than 100 deep"
