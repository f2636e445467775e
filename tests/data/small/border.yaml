# A patch touching the small area's north-east border (side WP0-WP1).
name: small/border
start: [43.70600, 10.47529]
seed: 12
patches:
  - center: [43.70621, 10.47556]
    peak: 100
    sigma: [3.5, 3.5]
