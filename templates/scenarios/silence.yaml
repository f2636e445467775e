# The round patch, with the navigation going silent for 5 s (the report's stuck-PAUSED
# incident) and noisier readings.
name: lake/silence
start: [43.70600, 10.47500]
seed: 7
patches:
  - center: [43.70615, 10.47549]
    peak: 100
    sigma: [8.0, 8.0]
    heading_deg: 0
sensor: {std_perc: 0.01, frequency: 10}
faults:
  nav_silence: [[60, 5]]      # [start s, duration s]
