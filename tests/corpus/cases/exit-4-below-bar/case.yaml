why: 'eval with a bar no run can meet: 4, the reports written'
argv: [eval, '{case}/ds', -o, '{out}/ev', --fail-under, f_measure=2]
exit: 4
stderr: '^topgrasp: below the bar: f_measure .* < 2\.0$'
writes: [ev, 'ev/*']
