why: 'eval on a folder that does not exist'
argv: [eval, '{case}/nowhere', -o, '{out}/ev']
exit: 1
stderr: 'nowhere: not a directory of scans'
