"""Reference motions: quintic trajectories, waypoints, the digging cycle and its soil profile."""
