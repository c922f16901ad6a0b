"""Learning diagnosis knowledge from force/torque traces: features, interpolation, SKIL, Q*, 1-NN.

Modules: data (UCI format), features (F1-F4), interpolation, knn, qstar, induction (SKIL),
forest (bagged SKIL trees), spec (attributes and enabling triples), evaluation (leave-one-out),
tables (the seed's Tables I and II), envelope (monitoring band), sammon and plots, cli.
"""
