why: 'SIGINT during an eval: 130, nothing written, no temporary file'
argv: [eval, '{samples}', -o, '{out}/ev', --workers, '1']
exit: 130
stderr: '^topgrasp: interrupted \(SIGINT\)$'
signal: INT
