why: '--set table.distance_threshold=.nan'
argv: [config, show, --set, table.distance_threshold=.nan]
exit: 2
stderr: "stage 'table': 'distance_threshold' must be a float in \\(0, inf\\); got nan"
