seed: 1
patches: []
current: [2.0, 1.0]
