why: 'config presets takes no argument (a preset name is for --preset)'
argv: [config, presets, seed-pcl]
exit: 2
stderr: '^topgrasp: got unexpected extra argument\(s\) \(seed-pcl\) \(see ''topgrasp config presets --help''\)$'
