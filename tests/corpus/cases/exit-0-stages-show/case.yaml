why: 'stages show hull'
argv: [stages, show, hull]
exit: 0
