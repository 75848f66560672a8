"""The gait engine: gait parameters in, a balanced joint trajectory for a robot body out."""
