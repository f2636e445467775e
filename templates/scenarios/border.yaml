# A patch touching the north-east border (side WP0-WP1).
name: lake/border
start: [43.70600, 10.47500]
seed: 3
patches:
  - center: [43.70639, 10.47563]   # 3 m inside the border: the contour crosses it
    peak: 100
    sigma: [7.0, 7.0]
    heading_deg: 0
