why: 'view -o with a suffix other than .png or .html'
argv: [view, '{case}/g.json', -o, '{out}/p.txt']
exit: 2
stderr: 'p\.txt'
