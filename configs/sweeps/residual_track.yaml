# Residual RL on Track: PPO learning a residual on CLIK + computed torque with a 30 % wrong model
# (configs/training/ppo.yaml's armgym/Track-v0+residual section: bound 0.35 of the torque limits,
# gamma 0.9, no success bonus, no control penalty), 5 seeds x 0.75 M env steps on the two-link
# arm (half of PPO's Track budget), beside that controller with the exact and the wrong model, on
# the benchmark's 64 held-out episodes. `armgym sweep residual_track` (local, 2 cores: 4 minutes
# here); keys: armgym.agents.sweep_config. The headline metric is the median over the episodes of
# the RMS tracking error. Measured: IQM 0.0048 m [0.0046, 0.0049] against 0.0201 m for the
# wrong-model controller and 0.0035 m for the exact one; success 0.938, the exact one's.
name: residual_track
envs:
  armgym/Track-v0: {}
robots: [two_link_planar]
agents:
  - {name: ppo_residual_clik_ct_0.3, algo: ppo, residual: "clik_ct:0.3"}
  - clik_ct
model_errors: [0.0, 0.3]
seeds: [0, 1, 2, 3, 4]
budget:
  timesteps: 750000
  eval_every: 250000
evaluation:
  seeds: [1000000, 1001000, 1002000, 1003000]
  episodes: 16
resources: {cpus_per_trial: 2, max_concurrent: 1}
retries: {max_failures: 2}
report: {reps: 10000, seed: 0}
