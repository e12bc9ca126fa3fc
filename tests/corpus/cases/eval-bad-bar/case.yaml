why: 'eval --fail-under without a number'
argv: [eval, '{samples}', --fail-under, f_measure=high, -o, '{out}/ev']
exit: 2
stderr: '--fail-under ''f_measure=high'''
