why: 'sim on a JSON that is no grasps document'
argv: [sim, '{case}/g.json', -o, '{out}/s.json']
exit: 1
stderr: 'g\.json: not a topgrasp\.grasps document'
