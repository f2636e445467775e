seed: 1
patches: []
drift: [0.1]
