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
