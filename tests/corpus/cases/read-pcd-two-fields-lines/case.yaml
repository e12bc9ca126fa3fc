why: 'a PCD with two FIELDS lines (pypcd4 kept the last, silently)'
argv: [detect, '{case}/two.pcd', -o, '{out}/x.json']
exit: 1
stderr: 'two\.pcd: bad PCD header: two FIELDS lines'
