why: 'a scene whose name starts with ''-'': one line, with the way to pass it'
argv: [detect, '-dash.ply']
exit: 2
stderr: '^topgrasp: no such option: -d \(a file name that starts with ''-'' goes after ''--'': topgrasp detect -- -dash\.ply\)$'
