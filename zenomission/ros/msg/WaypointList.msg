Waypoint[] waypoint_list
