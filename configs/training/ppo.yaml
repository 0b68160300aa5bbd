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
# Measured on this 2-core machine (64 seeded evaluation episodes, tolerance 0.05 m):
# - 512 envs x 32 steps, 10 epochs at lr 1e-3 learn about 3x faster per sample than the defaults;
# - generalised state-dependent exploration (gSDE: `use_sde`, noise re-drawn every 8 steps,
#   initial log std -2) is what made the arm precise: at 3 M steps 66 % success and a median final
#   error of 0.033 m, against 12 % and 0.17 m with plain Gaussian action noise (log std -1; -2
#   without gSDE: 2 %); at 6 M steps 86 % and 0.028 m. Torque noise drawn anew every step
#   averages out on the 100+ kg m^2 effective inertia (our reading), so it says little about the
#   final offset.
#   Noise drawn once per rollout (sde_sample_freq -1): 75 % at 3 M, 73 % at 6 M; log std -3 or -1:
#   62 % / 44 % at 3 M; a success bonus of 5 instead of 2: 56 % at 3 M.
# - with that alone the success rate peaked near 3 M steps and then fell as the updates grew large
#   (55 % at 8 M); stopping each update's epochs once the KL divergence passes 0.02 (`target_kl`)
#   keeps it improving: 91 % and a median final error of 0.020 m at 6 M steps (5 epochs instead:
#   88 %, 0.031 m; a linearly decaying learning rate instead: 41 %).
# - staggering the episode starts of the 512 envs (so that each rollout of 32 steps sees every
#   phase of the 200-step episodes) did not help (14 % vs 12 % at 3 M without gSDE).
armgym/Reach-v0:
  n_envs: 512
  n_steps: 32
  batch_size: 4096
  n_epochs: 10
  learning_rate: 0.001
  gamma: 0.99
  use_sde: true
  sde_sample_freq: 8
  target_kl: 0.02
  policy_kwargs: {net_arch: [128, 128], log_std_init: -2.0}
  env_kwargs: {reward_weights: {success: 2.0}}
# Track with the same setting. Measured before target_kl, with gSDE noise drawn once per rollout:
# 1.5 M steps gave a median RMS tracking error of 0.063 m (plain Gaussian noise: 0.92 m).
armgym/Track-v0:
  n_envs: 512
  n_steps: 32
  batch_size: 4096
  n_epochs: 10
  learning_rate: 0.001
  gamma: 0.99
  use_sde: true
  sde_sample_freq: 8
  target_kl: 0.02
  policy_kwargs: {net_arch: [128, 128], log_std_init: -2.0}
# Contact (two-link arm, f_d = 20 N) with the same setting, measured on the benchmark's 64
# held-out episodes: 3 M steps from scratch reach no success; the agent learns to lift the tool
# off the surface (RMS force error 20.0 N = f_d, the force term is flat there). With the
# `approach` shaping term (0.5) and a success bonus of 2 it stays in contact but presses too
# hard (median RMS force error 70 N, tracking 0.19 m). `force_ct` holds 3.8 N. The demo trains
# this setting for its budget and reports what it gets; the residual agent on `force_ct` is
# the one that learns here (README, "Residual RL").
armgym/Contact-v0:
  n_envs: 512
  n_steps: 32
  batch_size: 4096
  n_epochs: 10
  learning_rate: 0.001
  gamma: 0.99
  use_sde: true
  sde_sample_freq: 8
  target_kl: 0.02
  policy_kwargs: {net_arch: [128, 128], log_std_init: -2.0}
  env_kwargs: {reward_weights: {approach: 0.5, success: 2.0}}
