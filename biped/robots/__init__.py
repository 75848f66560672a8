"""Robot descriptions shipped with biped: servo configs (*.yaml, read by biped.servo.config) and MJCF models (*.xml, read by biped.sim and the gait planner)."""
