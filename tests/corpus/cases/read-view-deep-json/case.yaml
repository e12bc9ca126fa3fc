why: 'view of a 100k-deep JSON (internal error: RecursionError before)'
argv: [view, '{case}/deep.json', -o, '{out}/x.png']
exit: 1
stderr: 'deep\.json: JSON nested more than 100 deep'
