why: 'a scene in a format topgrasp does not read'
argv: [detect, '{case}/cloud.xyz', -o, '{out}/x.json']
exit: 1
stderr: 'cloud\.xyz.*unsupported extension'
