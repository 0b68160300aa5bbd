# PPO hyperparameters (rl-baselines3-zoo layout, see sac.yaml): the default agent of `armgym train`
# and `make demo`, on the native vector env (hundreds of robots per batched physics call).
# `env_kwargs` (armgym's addition to the layout) are passed to the training and evaluation envs;
# command-line env kwargs override them.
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
# Measured on this 2-core machine (runs of 4-5 min, 64 seeded evaluation episodes): 512 envs x 32
# steps, 10 epochs at lr 1e-3 and an initial action std of e^-1 learn about 3x faster per sample than
# the defaults; a success bonus of 2 per step (the success criterion itself unchanged) raised the
# success rate at 4.7 M steps from 6 % to 19 % (median final error 0.15 m). A linearly decaying
# learning rate (`lin_0.001`, the zoo's syntax, supported) did not help (8 % at 6 M steps).
armgym/Reach-v0:
  n_envs: 512
  n_steps: 32
  batch_size: 4096
  n_epochs: 10
  learning_rate: 0.001
  gamma: 0.99
  policy_kwargs: {net_arch: [128, 128], log_std_init: -1.0}
  env_kwargs: {reward_weights: {success: 2.0}}
armgym/Track-v0:
  n_envs: 512
  n_steps: 32
  batch_size: 4096
  n_epochs: 10
  learning_rate: 0.001
  gamma: 0.99
  policy_kwargs: {net_arch: [128, 128], log_std_init: -1.0}
