# A round patch drifting south-east at 2 cm/s.
name: lake/drift
start: [43.70600, 10.47500]
seed: 9
patches:
  - center: [43.70625, 10.47545]
    peak: 100
    sigma: [7.0, 7.0]
    heading_deg: 0
drift: [-0.01, 0.02]          # metres/second north, east
