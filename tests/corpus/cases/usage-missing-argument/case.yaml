why: 'detect without a scene'
argv: [detect]
exit: 2
stderr: '^topgrasp: missing argument ''scenes'' \(see ''topgrasp detect --help''\)$'
