why: 'detect --format of an unknown kind'
argv: [detect, '{samples}/seed_world.ply', --format, xml]
exit: 2
stderr: '^topgrasp: invalid value for ''--format'': ''xml'' is not one of ''json'', ''graspnet'' \(see ''topgrasp detect --help''\)$'
