seed: 1
patches: []
sensor: {lag_s: 1.0, dropout: 1.0}
