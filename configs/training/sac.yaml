# SAC hyperparameters, rl-baselines3-zoo layout: `default` plus one section per env id that
# overrides it. Native YAML values only (no strings to evaluate). `n_envs` native vector envs feed
# the replay buffer; `normalize` wraps them in VecNormalize (statistics saved with the model).
default:
  policy: MlpPolicy
  n_envs: 8
  learning_rate: 0.001
  buffer_size: 200000
  learning_starts: 2000
  batch_size: 256
  tau: 0.02
  gamma: 0.98
  train_freq: 1
  gradient_steps: 1
  normalize: true
  policy_kwargs: {net_arch: [256, 256]}
# Two-link Reach within 10 minutes on this 2-core machine (the wall clock is the budget; SB3's
# gradient steps bound it). Measured on the benchmark's 64 held-out episodes, seed 0: 16 envs
# feeding the buffer, 2 gradient steps per vector step (8 env steps per gradient step), 128 x 128
# networks and the success bonus reach 0.81 after 10 min (586 k env steps, mean final error
# 0.033 m; held-out success while training 0.44 at 0.3 M steps, 1.0 at 0.4 M, 0.88 at 0.5 M): at
# the 0.8 target, not past it with margin. The same with gSDE (sde_sample_freq 8, log std -3),
# which PPO needed here: 0.22 after 10 min (291 k steps: each step costs twice as much).
# Measured again after the simulation's Euler substeps were inlined (#17), same config: 0.92
# (seed 0, 672 k env steps in 10 min, mean final error 0.031 m) and 0.89 (seed 1, 637 k, 0.040 m).
# Seeds 2, 3 and 4: 0.86 (650 k), 0.797 (659 k) and 0.875 (685 k); the 5 seeds' IQM 0.875
# [0.818, 0.911].
armgym/Reach-v0:
  n_envs: 16
  gradient_steps: 2
  learning_starts: 5000
  policy_kwargs: {net_arch: [128, 128]}
  env_kwargs: {reward_weights: {success: 2.0}}
armgym/Track-v0:
  gamma: 0.95
