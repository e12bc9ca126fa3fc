why: 'learn generate --force over a set: replaced, all together'
argv: [learn, generate, '{out}', --grasps, '1', --force]
exit: 0
before: {labels.json: "the user's labels\n"}
writes: [labels.json, scene_00.ply]
