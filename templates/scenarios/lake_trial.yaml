# The report's lake trial, as the water was: the round patch with the GPS 2 m off (north
# 1.6 m, east -1.2 m), a 0.1 m/s current setting the vehicle south-east, and a sensor
# that answers with a 1.5 s lag. The planner sees only the reported position and the
# lagged readings; the log and the summary score the true path.
name: lake/trial
start: [43.70600, 10.47500]   # launch position, lat/lon
seed: 21
patches:
  - center: [43.70615, 10.47549]
    peak: 100
    sigma: [8.0, 8.0]
    heading_deg: 0
current: [-0.07, 0.07]        # m/s north, east: 0.1 m/s towards the south-east
nav:
  bias_m: [1.6, -1.2]         # m north, east: 2 m
  noise_std_m: 0.0
  walk_m_per_sqrt_s: 0.0
sensor: {lag_s: 1.5}
