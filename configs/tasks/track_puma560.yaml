# Tracking with the PUMA 560 in joint-position control (an inner PD loop at the simulation rate).
id: armgym/Track-v0
kwargs:
  robot: puma560
  control: position
