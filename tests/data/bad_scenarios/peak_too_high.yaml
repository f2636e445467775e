seed: 1
patches:
  - center: [43.7, 10.47]
    peak: 150
    sigma: [3, 3]
