# A round patch in the middle of the sample lake.
name: lake/round
start: [43.70600, 10.47500]   # launch position, lat/lon
seed: 7                       # seeds every random draw of the run
patches:                      # concentration = min(100, sum of blobs), percent of full scale
  - center: [43.70615, 10.47549]
    peak: 100                 # percent at the centre
    sigma: [8.0, 8.0]         # metres along the major and the minor axis
    heading_deg: 0            # major axis, degrees clockwise from north
