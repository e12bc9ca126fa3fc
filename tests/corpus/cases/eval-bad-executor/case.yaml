why: 'eval --executor of an unknown kind'
argv: [eval, '{samples}', --executor, slurm, -o, '{out}/ev']
exit: 2
stderr: executor
