# Reach on the bigger arms: the default agent (configs/training/ppo.yaml's armgym/Reach-v0@puma560
# and @panda sections: gravity-compensated joint position control) trained with 5 seeds, the PUMA
# 560 for 15 M env steps and the Panda for 20 M, beside the analytic controllers with the exact
# and a 30 % wrong model (torque control), all on the benchmark's 64 held-out episodes. Each
# trained policy is evaluated with the actuation it learned with (armgym.agents.sweep_config).
# `armgym sweep arms` (local, 2 cores: about 2 h here, the PUMA's runs about 15 min each); keys:
# armgym.agents.sweep_config.
# Measured with the PUMA at 10 M steps: success IQM PUMA 0.589 [0.479, 0.766] (seeds 0.828,
# 0.641, 0.453, 0.531, 0.594, still rising), Panda 0.859 [0.792, 0.917]; every controller 1.000
# with either model. The same five PUMA runs resumed (`armgym train --resume RUN --timesteps N`,
# the same seeds and settings) and evaluated on the same episodes: 20 M 0.766 [0.661, 0.854]
# (0.875, 0.781, 0.641, 0.703, 0.812), 30 M 0.818 [0.745, 0.859] (0.875, 0.828, 0.719, 0.797,
# 0.828); so the PUMA's budget is 30 M. A run trained in one go differs from a resumed one in its
# env resets and random streams at 10 M and 20 M. The PUMA's half of this file trained 30 M in
# one go (5 seeds): 0.818 [0.760, 0.901] (0.922, 0.781, 0.750, 0.812, 0.859), the IQM between
# 0.78 and 0.83 from 16 M to 30 M: more steps do not buy the margin. The previous
# session's VM, same code and seeds, 10 M: PUMA 0.667 [0.604, 0.750]; Panda 0.823 [0.766, 0.854]
# at 10 M, 0.880 [0.854, 0.901] resumed to 15 M.
# The Panda's five 15 M runs resumed to 20 M: 0.906 [0.833, 0.943] (0.812, 0.922, 0.953, 0.922,
# 0.875), every seed and the interval above 0.8; so the Panda's budget is 20 M. Seed 0 trained
# 20 M in one go (the slow test): 0.859.
# The PUMA's section then changed (ppo.yaml: 256 x 256 networks at 3e-4 and the precision term).
# Its half of this file, 15 M steps in one go (5 seeds, 9.5 to 10.5 min each here): 0.865
# [0.818, 0.875] (0.859, 0.875, 0.859, 0.797, 0.875; seed 3 still rising, 0.719, 0.766, 0.797 at
# 9, 12, 15 M), median final error IQM 10.6 mm (29 mm before); so the PUMA's budget is 15 M.
name: arms
envs:
  armgym/Reach-v0: {}
robots: [puma560, panda]
agents: [ppo, clik_ct, osc_ct, pd_gravity]
model_errors: [0.0, 0.3]
seeds: [0, 1, 2, 3, 4]
budget:
  timesteps: {armgym/Reach-v0@puma560: 15000000, armgym/Reach-v0@panda: 20000000}
  eval_every: 2000000
evaluation:
  seeds: [1000000, 1001000, 1002000, 1003000]
  episodes: 16
resources: {cpus_per_trial: 2, max_concurrent: 1}
retries: {max_failures: 2}
report: {reps: 10000, seed: 0}
