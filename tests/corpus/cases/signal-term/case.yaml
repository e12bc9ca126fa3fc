why: 'SIGTERM during an eval: 143, nothing written, no temporary file'
argv: [eval, '{samples}', -o, '{out}/ev', --workers, '2']
exit: 143
stderr: '^topgrasp: stopped \(SIGTERM\)$'
signal: TERM
