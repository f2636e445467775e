name: x
seed: 1
