why: 'learn train on a labelled set whose scene cloud is the 193-byte PLY of 10^8 vertices'
argv: [learn, train, '{case}/set', -o, '{out}/m.json']
exit: 1
stderr: 'list\.ply: truncated binary_little_endian PLY: header declares 100000000 vertices'
