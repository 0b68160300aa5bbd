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
# The PUMA 560 and the Panda learn Reach with the env's joint position control (the action is a
# joint target inside the limits, held by the env's inner PD loop; the policy must learn the
# gravity offsets), not with torques. Measured on the benchmark's 64 held-out episodes, seed 0:
# PUMA, torques, 10 M steps: 0.45 (saturating its torques); position control 0.62 at 3 M, 0.73
# at 10 M (held-out success while training 0.50 at 3 M, then 0.67 to 0.73 from 5 M to 9 M); the
# Panda with position control 0.77 at 10 M. Velocity control (0.02 at 3 M) and position targets
# relative to the current q (q + 0.2 a: 0.02 at 5 M) do not learn: at a zero action the arm
# falls under gravity. With position control, 256 x 256 networks: 0.05 at 4 M; an initial
# log std of -3.5: 0.00 at 5 M; a learning rate of 3e-4: 0.44 to 0.56 from 5 M to 8 M steps
# (training evaluations). A trained policy refuses an env with another control mode: make
# the evaluation env with control="position" (a sweep: in its env kwargs).
armgym/Reach-v0@puma560:
  env_kwargs: {control: position}
armgym/Reach-v0@panda:
  env_kwargs: {control: position}
# Track with the same setting and the success bonus (2 while within the 0.05 m tolerance).
# Measured on the benchmark's 64 held-out episodes, seed 0, RMS tracking error mean / median over
# episodes: without the bonus 1.5 M steps gave 0.123 m IQM over 5 seeds, and 6 M steps no better
# (0.154 / 0.129 m: the error settles at about 0.1 m within 20 steps and stays); with the bonus
# 0.072 / 0.025 m at 1.5 M, 0.067 / 0.031 m at 3 M, 0.063 / 0.030 m at 6 M (success 0.78 to
# 0.80). A training tolerance of 0.02 m for the bonus: 0.082 / 0.032 m at 3 M. (Before target_kl,
# with gSDE noise drawn once per rollout: a median of 0.063 m at 1.5 M; plain Gaussian noise 0.92 m.)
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
  env_kwargs: {reward_weights: {success: 2.0}}
# Contact (two-link arm, f_d = 20 N) with the same setting, measured on the benchmark's 64
# held-out episodes: 3 M steps from scratch reach no success; the agent learns to lift the tool
# off the surface (RMS force error 20.0 N = f_d, the force term is flat there). With the
# `approach` shaping term (0.5) and a success bonus of 2 it stays in contact but presses too
# hard (median RMS force error 70 N, tracking 0.19 m). `force_ct` holds 3.8 N. The residual
# agent on `force_ct:0.3` is the one that learns here (median RMS force error 2.8 N at 1.5 M
# steps, this section's setting): it is the demo's Contact agent (README, "Residual RL").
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
