why: 'learn train on labels of 1e308 (a numpy RuntimeWarning on stderr before)'
argv: [learn, train, '{case}/set', -o, '{out}/m.json']
exit: 1
stderr: 'labels\.json: scenes\[0\]\.grasps\[0\]\.label: must be a finite non-zero 3-vector \[x, y, z\] within \+-1e\+06'
