"""Robot descriptions shipped with biped (MJCF files read by biped.sim and the gait planner)."""
