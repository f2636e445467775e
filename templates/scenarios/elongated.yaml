# An elongated (3:1) patch, rotated 30 degrees from north.
name: lake/elongated
start: [43.70600, 10.47500]
seed: 11
patches:
  - center: [43.70625, 10.47560]
    peak: 100
    sigma: [12.0, 4.0]
    heading_deg: 30
