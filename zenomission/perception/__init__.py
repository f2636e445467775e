"""The planner's perception: the maps and patch estimates it builds from its readings."""
