# Reaching with the 7-DoF Panda under model uncertainty and disturbances (sim-to-real style).
id: armgym/Reach-v0
kwargs:
  robot: panda
  randomize: {mass: 0.1, friction: 0.3}
  disturbance_std: [2.0, 0.2]
