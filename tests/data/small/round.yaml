# A round patch in the middle of the small area.
name: small/round
start: [43.70600, 10.47529]
seed: 11
patches:
  - center: [43.70611, 10.47549]
    peak: 100
    sigma: [3.5, 3.5]
