why: 'learn cv --features with an unknown name'
argv: [learn, cv, '{samples}/grasp_labels', --features, wavelets]
exit: 2
stderr: '--features ''wavelets'': expected one of planar'
