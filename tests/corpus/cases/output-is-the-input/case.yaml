why: '-o names the scene itself: refused, the scene kept'
argv: [detect, '{case}/plane.ply', -o, '{case}/plane.ply']
exit: 2
stderr: 'plane\.ply: is an input file'
