why: 'eval --workers that is not a number'
argv: [eval, x, --workers, many]
exit: 2
stderr: '^topgrasp: invalid value for ''--workers''.*\(see ''topgrasp eval --help''\)$'
