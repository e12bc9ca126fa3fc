why: 'a misspelt option of a subcommand'
argv: [learn, cv, d, --fold, '3']
exit: 2
stderr: 'no such option: --fold; did you mean --folds.*\(see ''topgrasp learn cv --help''\)$'
