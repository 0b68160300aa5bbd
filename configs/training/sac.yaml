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
armgym/Reach-v0:
  n_envs: 8
armgym/Track-v0:
  gamma: 0.95
