Header header

marta_msgs/Position position

marta_msgs/Euler orientation

marta_msgs/Quaternion quaternion

geometry_msgs/Vector3 ned_speed

geometry_msgs/Vector3 omega_body

uint8 gps_status

bool initialized
