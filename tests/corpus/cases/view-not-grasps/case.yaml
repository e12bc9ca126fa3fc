why: 'view on a JSON that is no grasps document'
argv: [view, '{case}/g.json', -o, '{out}/p.png']
exit: 1
stderr: 'g\.json: not a topgrasp\.grasps document'
