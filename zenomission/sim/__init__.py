"""The closed-loop simulator: patch field, sensor, maps, vehicle stub, simulated clock."""
