# zenomission parameter file: every key, with its default where it has one.
# Copy this file, replace the vertices with your work area's, then run
#   zenomission validate YOUR_FILE.yaml
# Positions are [lat, lon] in decimal degrees (WGS84), latitude first.

# --- frames -------------------------------------------------------------------
Olocal: [0, 0, 0]            # the report's Local origin in NED; zenomission derives the
                             # origin itself (a corner of the circumscribed grid) and only
                             # warns if this is not [0, 0, 0]

# --- grid and mapping ---------------------------------------------------------
dimensioni_celle: [1, 1]     # grid cell size [m along rows, m along columns], > 0
r: 3                         # interpolation radius of the mapping [m], > 0
size: 7                      # side of the window the planner inspects [cells], odd, >= 3

# --- sensor ---------------------------------------------------------------------
frequency: 10                # sensor rate [Hz], > 0
std_perc: 0.0026             # sensor noise, standard deviation as a fraction of full scale, >= 0

# --- circumnavigation levels (pollutant x reliability, fractions 0..1) ---------
soglia: 0.6                  # level to go round at; 0 < sogliaAvvicinamento < soglia <= 1
sogliaAvvicinamento: 0.4     # level at which the vehicle starts steering towards the patch

# --- work area: exactly four vertices, counter-clockwise seen from above, ------
# --- WP0 the easternmost; every vertex within 1 km of every other ---------------
WP0: [43.706144064520120, 10.476042510093047]
WP1: [43.706683743126035, 10.475253099163552]
WP2: [43.706108194470780, 10.474939590251552]
WP3: [43.705697317829156, 10.475719979341854]

# --- optional: the vehicle and the mission --------------------------------------
speed: 0.5                   # cruise speed [m/s], > 0
depth: 0.0                   # waypoint depth [m], positive down, >= 0 (0 = surface)
control_mode: depth          # "depth" or "altitude" (the WaypointList's control_mode)
altitude: 0.0                # height above the bottom in altitude mode [m], >= 0
recovery: [43.706144064520120, 10.476042510093047]   # where the vehicle comes home; default WP0
border_clearance: 1.0        # distance kept from the work-area border by generated waypoints [m]
nav_uncertainty_m: 0.0       # how wrong the vehicle's position may be [m]; kept from the border on top of border_clearance
# launch: [43.70600, 10.47500]  # optional: where the vehicle is put in the water (surveyed), lat/lon; default the recovery point
correct_launch_offset: true  # with nav_uncertainty_m > 0: the navigation's offset at the launch point (its first 50 fixes, standing there) is taken off every position
max_current: 0.0             # the strongest water current expected [m/s]: allowed for near the border until it is measured
turn_rate_deg_s: 20.0        # the vehicle's turn rate [deg/s] (Zeno 20; a BlueROV2 about 60; a small boat 30)
accel_mps2: 0.25             # the vehicle's acceleration [m/s^2]
waypoint_stop: false         # true: the vehicle stops at every waypoint of a mission (ArduSub in AUTO)
# tracking_speed: 0.5        # optional: speed going round a patch [m/s], <= speed; default speed, capped to turn within 1.4 m
# max_mission_s: 3600        # optional time budget [s]: the planner heads home in time to be back by then
sensor_lag_s: 0.0            # the sensor's response time constant [s]: readings are placed where the vehicle was that long ago
