why: 'view of a JSON holding a 5000-digit integer (Python refuses to convert it)'
argv: [view, '{case}/big.json', -o, '{out}/x.png']
exit: 1
stderr: 'big\.json: not valid JSON: Exceeds the limit \(4300 digits\)'
