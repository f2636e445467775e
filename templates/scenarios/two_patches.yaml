# Two separate patches.
name: lake/two
start: [43.70600, 10.47500]
seed: 5
patches:
  - center: [43.70600, 10.47540]
    peak: 100
    sigma: [5.0, 5.0]
    heading_deg: 0
  - center: [43.70645, 10.47540]
    peak: 100
    sigma: [5.0, 5.0]
    heading_deg: 0
