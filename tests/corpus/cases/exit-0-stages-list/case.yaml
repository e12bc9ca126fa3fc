why: 'stages list'
argv: [stages, list]
exit: 0
