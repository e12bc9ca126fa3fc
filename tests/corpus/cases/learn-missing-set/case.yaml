why: 'learn cv on a folder that does not exist'
argv: [learn, cv, '{case}/nowhere']
exit: 1
stderr: 'nowhere: no such folder'
