why: 'config show'
argv: [config, show]
exit: 0
