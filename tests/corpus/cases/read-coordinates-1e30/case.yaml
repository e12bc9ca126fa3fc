why: 'a cloud with a point at x = 1e30 (a RuntimeWarning from voxels.py, then an internal error)'
argv: [detect, '{case}/far.ply', -o, '{out}/x.json']
exit: 1
stderr: 'far\.ply: a coordinate of 1e\+30; topgrasp reads coordinates within \+-1e\+06'
