seed: 1
patches:
  - center: [43.7, 10.47]
    sigma: [3, -1]
