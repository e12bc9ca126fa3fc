why: 'a bad model with a scene that gets no grasp: still refused (it used to be never read)'
argv: [detect, '{case}/plane.ply', -o, '{out}/x.json', --orientation-model, '{case}/m.json']
exit: 2
stderr: 'm\.json: not a topgrasp orientation model'
