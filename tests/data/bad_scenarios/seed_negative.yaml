seed: -3
patches: []
