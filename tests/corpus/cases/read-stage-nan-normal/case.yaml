why: 'a stage file whose header document has a NaN table normal'
argv: [stage, cluster, '{case}/table.ply', -o, '{out}/next.ply']
exit: 1
stderr: "table\\.ply: its header.s document: not valid JSON: NaN is not a number JSON allows"
