# Full-pose reaching with the PUMA 560 (position and orientation goals).
id: armgym/Reach-v0
kwargs:
  robot: puma560
  goal: pose
  success_tolerance: 0.02
