# Reach on the bigger arms: the default agent (configs/training/ppo.yaml's armgym/Reach-v0@puma560
# and @panda sections: gravity-compensated joint position control) trained with 5 seeds, the PUMA
# 560 for 10 M env steps and the Panda for 15 M, beside the analytic controllers with the exact
# and a 30 % wrong model (torque control), all on the benchmark's 64 held-out episodes. Each
# trained policy is evaluated with the actuation it learned with (armgym.agents.sweep_config).
# `armgym sweep arms` (local, 2 cores: 80 minutes here); keys: armgym.agents.sweep_config.
# Measured: success IQM PUMA 0.589 [0.479, 0.766], Panda 0.859 [0.792, 0.917]; every controller
# 1.000 with either model. The previous session's VM, same code and seeds: PUMA 0.667
# [0.604, 0.750]; Panda 0.823 [0.766, 0.854] at 10 M, 0.880 [0.854, 0.901] resumed to 15 M.
name: arms
envs:
  armgym/Reach-v0: {}
robots: [puma560, panda]
agents: [ppo, clik_ct, osc_ct, pd_gravity]
model_errors: [0.0, 0.3]
seeds: [0, 1, 2, 3, 4]
budget:
  timesteps: {armgym/Reach-v0@puma560: 10000000, armgym/Reach-v0@panda: 15000000}
  eval_every: 2000000
evaluation:
  seeds: [1000000, 1001000, 1002000, 1003000]
  episodes: 16
resources: {cpus_per_trial: 2, max_concurrent: 1}
retries: {max_failures: 2}
report: {reps: 10000, seed: 0}
