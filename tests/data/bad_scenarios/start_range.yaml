seed: 1
patches: []
start: [43.7, 200]
