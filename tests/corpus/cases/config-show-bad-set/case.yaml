why: 'config show with an unknown stage in --set'
argv: [config, show, --set, tabel.x=1]
exit: 2
stderr: 'unknown stage ''tabel'''
