why: 'eval -o a folder whose report.json is a FIFO: refused before any scan'
argv: [eval, '{samples}', -o, '{out}']
exit: 2
stderr: '--output .*/report\.json: it is a FIFO'
