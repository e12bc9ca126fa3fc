why: 'learn generate into an existing file: refused, the file kept'
argv: [learn, generate, '{out}/afile', --grasps, '1']
exit: 2
stderr: 'OUTPUT .*afile: is a file; generate writes a folder'
before: {afile: "what the user had\n"}
