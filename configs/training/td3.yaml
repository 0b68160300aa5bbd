# TD3 hyperparameters (rl-baselines3-zoo layout, see sac.yaml).
default:
  policy: MlpPolicy
  n_envs: 8
  learning_rate: 0.001
  buffer_size: 200000
  learning_starts: 2000
  batch_size: 256
  gamma: 0.98
  train_freq: 1
  gradient_steps: 1
  normalize: true
  action_noise_std: 0.1
  policy_kwargs: {net_arch: [256, 256]}
# Two-link Reach within 10 minutes on this 2-core machine (the wall clock is the budget: SB3's
# TD3 gradient steps, not the env, bound it). Measured on the benchmark's 64 held-out episodes:
# 16 envs feeding the buffer with 2 gradient steps per vector step (8 env steps per gradient
# step), 128 x 128 networks, action noise 0.2 and the success bonus reach 0.84 (seed 0, 653 k env
# steps, mean final error 0.029 m) and 0.80 (seed 1, 570 k steps, 0.032 m) after 10 min: at the
# 0.8 target, not past it with margin. Held-out success while training (seed 0): 0.19 at 0.3 M
# steps, 0.75 at 0.4 M, 0.88 at 0.6 M; still rising at the 10 min mark. With a busy second core
# the same run reached 0.50 (333 k steps). Measured again after the simulation's Euler substeps
# were inlined (#17), same config: 0.875 on both seeds (1.13 M and 1.11 M env steps in 10 min,
# mean final error 0.029 and 0.027 m; held-out success while training 0.94 to 1.0 from 0.7 M on).
# Seeds 2, 3 and 4: 0.938 (915 k steps), 0.938 (1.03 M) and 0.953 (1.04 M); the 5 seeds' IQM
# 0.917 [0.875, 0.948].
armgym/Reach-v0:
  n_envs: 16
  gradient_steps: 2
  learning_starts: 5000
  action_noise_std: 0.2
  policy_kwargs: {net_arch: [128, 128]}
  env_kwargs: {reward_weights: {success: 2.0}}
