why: 'sim on grasps whose scan has no ground-truth sidecar'
argv: [sim, '{case}/g.json', -o, '{out}/s.json']
exit: 1
stderr: 'g\.json: no ground truth .*nowhere\.gt\.json beside its scan, nor in .*; give it with --truth'
