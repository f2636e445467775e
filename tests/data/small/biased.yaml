# The small area's round patch, with a GPS that is 1.5 m north and 1.0 m west of the truth.
name: small/biased
start: [43.70600, 10.47529]
seed: 11
patches:
  - center: [43.70611, 10.47549]
    peak: 100
    sigma: [3.5, 3.5]
nav:
  bias_m: [1.5, -1.0]
