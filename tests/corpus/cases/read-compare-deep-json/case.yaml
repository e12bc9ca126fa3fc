why: 'eval --compare of two 100k-deep JSON files (internal error: RecursionError before)'
argv: [eval, --compare, '{case}/deep.json', '{case}/deep.json']
exit: 1
stderr: 'deep\.json: JSON nested more than 100 deep'
