why: 'learn generate into a folder holding a set: refused without --force'
argv: [learn, generate, '{out}', --grasps, '1']
exit: 2
stderr: 'OUTPUT .*labels\.json: exists already.*--force'
before: {labels.json: "the user's labels\n", scene_00.ply: "the user's scene\n"}
