# Force-controlled sliding on a compliant table with the PUMA 560.
id: armgym/Contact-v0
kwargs:
  robot: puma560
  desired_force: 20.0
