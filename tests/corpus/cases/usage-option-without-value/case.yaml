why: '-o at the end, without its value'
argv: [detect, x.ply, -o]
exit: 2
stderr: '^topgrasp: option ''-o'' requires an argument \(see ''topgrasp detect --help''\)$'
