why: 'learn train -o names a directory where the model file goes'
argv: [learn, train, '{samples}/grasp_labels', -o, '{out}/model']
exit: 2
stderr: '--output .*/model: it is a directory$'
