# The small area for ArduSub (a BlueROV2 in the vectored frame), 1 m deep.

# Sistemi di riferimento
Olocal: [0, 0, 0] # origine LOCAL espressa in NED

# Dati Griglia
dimensioni_celle : [1,1] # [m x m]
r : 3 # raggio di interpolazione [m]
size : 7 # dimensione della matrice productPositionFlag

# Dati sensore
frequency: 10 # [Hz]
std_perc: 0.0026

# Soglie circumnavigazione
soglia : 0.6 # in modo che il minimo sia 0.6 (inquinante*affidabilita)
sogliaAvvicinamento: 0.4 # soglia per avvicinarsi alla macchia (inquinante*affidabilita)

# Vertici area di lavoro in ll
WP0: [43.706209763, 10.475700965]
WP1: [43.706265231, 10.475398388]
WP2: [43.705996239, 10.475276302]
WP3: [43.70593777, 10.475590244]
depth: 1.0
# ArduSub's AUTO stops at every waypoint (see the README: Vehicles that stop at every
# waypoint; against ArduSub SITL, simulate with these takes 0.89x of its mission time).
waypoint_stop: true
accel_mps2: 0.2
