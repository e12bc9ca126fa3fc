why: 'a 150-byte PCD whose COUNT promises 10^9 values a point (grew past 5 GB before)'
argv: [detect, '{case}/count.pcd', -o, '{out}/x.json']
exit: 1
stderr: 'count\.pcd: bad PCD header: 1000000002 values a point'
