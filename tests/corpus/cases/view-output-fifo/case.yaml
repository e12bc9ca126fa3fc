why: 'view -o names a FIFO: refused before the JSON is read'
argv: [view, '{case}/g.json', -o, '{out}/p.png']
exit: 2
stderr: '--output .*/p\.png: it is a FIFO'
