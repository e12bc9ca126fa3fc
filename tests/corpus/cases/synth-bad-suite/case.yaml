why: 'synth --suite of an unknown kind'
argv: [synth, --suite, everything, -o, '{out}/s']
exit: 2
stderr: '--suite must be one of'
