seed: 1
patches: [
