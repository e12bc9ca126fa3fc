why: 'SIGHUP during an eval: 129, nothing written, no temporary file'
argv: [eval, '{samples}', -o, '{out}/ev', --workers, '1']
exit: 129
stderr: '^topgrasp: stopped \(SIGHUP\)$'
signal: HUP
