# PPO hyperparameters (rl-baselines3-zoo layout, see sac.yaml).
default:
  policy: MlpPolicy
  n_envs: 64
  n_steps: 64
  batch_size: 1024
  n_epochs: 5
  learning_rate: 0.0003
  gamma: 0.98
  gae_lambda: 0.95
  ent_coef: 0.0
  clip_range: 0.2
  normalize: true
  policy_kwargs: {net_arch: [128, 128]}
