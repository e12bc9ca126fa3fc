why: 'learn cv --features with an unknown name'
argv: [learn, cv, '{samples}/grasp_labels', --features, wavelets]
exit: 2
stderr: '^topgrasp: invalid value for ''--features'': ''wavelets'' is not one of ''planar'', ''ellipsoid'', ''ellipsoid-unit'' \(see ''topgrasp learn cv --help''\)$'
