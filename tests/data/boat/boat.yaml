# A 64 m x 48 m work area on the sample lake for an ArduRover boat: legs kept 8 m off the border (WP_RADIUS 3 in SITL, and a 180-degree turn at a transect end, which overshoots by some 8 m at an acute corner).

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
WP0: [43.706357845, 10.475873624]
WP1: [43.706459466, 10.475314628]
WP2: [43.705953236, 10.475084408]
WP3: [43.705846074, 10.475664385]
border_clearance: 8.0
# The boat is recovered 8.5 m inside the WP0 corner (a jetty), where it can stop and hold.
recovery: [43.706303046, 10.475741220]
