"""The simulated assembly cell: a pymunk SCARA robot, sensors, elementary operations, faults."""
