why: 'a PCD naming field x twice'
argv: [detect, '{case}/dup.pcd', -o, '{out}/x.json']
exit: 1
stderr: "dup\\.pcd: bad PCD header: field 'x' appears twice in FIELDS"
