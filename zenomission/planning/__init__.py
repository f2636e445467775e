"""The online planner: phases, mission sequencing, trackers (one strategy per module)."""
