seed: 1
patches:
  - center: [43.7]
    sigma: [3, 3]
