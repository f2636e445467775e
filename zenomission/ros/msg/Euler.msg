float64 roll
float64 pitch
float64 yaw
