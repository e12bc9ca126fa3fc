why: 'synth --suite of an unknown kind'
argv: [synth, --suite, everything, -o, '{out}/s']
exit: 2
stderr: '^topgrasp: invalid value for ''--suite'': ''everything'' is not one of ''samples'', ''failure-modes'' \(see ''topgrasp synth --help''\)$'
