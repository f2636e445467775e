seed: 1
patches: []
sensor: {frequency: 0}
