why: 'stages show with an unknown stage'
argv: [stages, show, tabel]
exit: 2
stderr: 'unknown stage ''tabel'''
