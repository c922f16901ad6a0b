"""Learning diagnosis knowledge from force/torque traces: features, interpolation, SKIL, Q*, 1-NN."""
