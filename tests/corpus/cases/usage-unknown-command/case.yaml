why: 'an unknown command'
argv: [frobnicate]
exit: 2
stderr: '^topgrasp: no such command ''frobnicate'' \(see ''topgrasp --help''\)$'
