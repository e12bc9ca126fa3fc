why: 'a 193-byte PLY declaring 10^8 vertices with a property list (20 s and 2 GB before)'
argv: [detect, '{case}/list.ply', -o, '{out}/x.json']
exit: 1
stderr: 'list\.ply: truncated binary_little_endian PLY: header declares 100000000 vertices, file holds at most 3'
