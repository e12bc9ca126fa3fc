why: 'a binary PCD cut short'
argv: [stage, crop, '{case}/cut.pcd', -o, '{out}/s.ply']
exit: 1
stderr: 'cut\.pcd.*truncated'
