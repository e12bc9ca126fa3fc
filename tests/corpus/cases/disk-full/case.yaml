why: 'the disk fills up while the grasps JSON is written (a file size limit): one line naming it, the earlier result intact'
argv: [detect, '{samples}/seed_world.ply', -o, '{out}/x.json', -q]
exit: 1
stderr: '^topgrasp: .*/x\.json: cannot write: File too large$'
before: {x.json: "the earlier result\n", x.md: "its report\n"}
fsize: 20000
