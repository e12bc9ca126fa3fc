why: 'eval --compare on files that are not reports'
argv: [eval, --compare, '{case}/a.json', '{case}/b.json']
exit: 1
stderr: 'a\.json'
