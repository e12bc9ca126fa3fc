why: 'an unknown option: one line, not Typer''s box'
argv: [detect, x.ply, --frobnicate]
exit: 2
stderr: '^topgrasp: no such option: --frobnicate; did you mean --format\? \(see ''topgrasp detect --help''\)$'
