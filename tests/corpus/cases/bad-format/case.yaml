why: 'detect --format of an unknown kind'
argv: [detect, '{samples}/seed_world.ply', --format, xml]
exit: 2
stderr: '--format ''xml'': expected ''json'' or ''graspnet'''
