# Track with the success bonus and the precision term (configs/training/ppo.yaml's Track section,
# since #15): the default agent trained with 5 seeds for 10 M env steps on the two-link arm, beside the
# computed-torque controllers with the exact and a 30 % wrong model, on the benchmark's 64
# held-out episodes. `armgym sweep track` (local, 2 cores: 23 minutes here); keys:
# armgym.agents.sweep_config. The headline metric is the median over the episodes of the RMS
# tracking error (armgym.agents.evaluation: about a fifth of the paths leave the workspace).
name: track
envs:
  armgym/Track-v0: {}
robots: [two_link_planar]
agents: [ppo, clik_ct, osc_ct]
model_errors: [0.0, 0.3]
seeds: [0, 1, 2, 3, 4]
budget:
  timesteps: 10000000
  eval_every: 1000000
evaluation:
  seeds: [1000000, 1001000, 1002000, 1003000]
  episodes: 16
resources: {cpus_per_trial: 2, max_concurrent: 1}
retries: {max_failures: 2}
report: {reps: 10000, seed: 0}
