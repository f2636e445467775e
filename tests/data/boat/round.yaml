# A round patch in the middle of the boat's area.
name: boat/round
start: [43.70592, 10.47510]
seed: 13
patches:
  - center: [43.70616, 10.47550]
    peak: 100
    sigma: [6.0, 6.0]
