# Parametri missione Inquinante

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
WP0: [43.706144064520120, 10.476042510093047]
WP1: [43.706683743126035, 10.475253099163552]
WP2: [43.706108194470780, 10.474939590251552]
WP3: [43.705697317829156, 10.475719979341854]
max_current: -0.1
