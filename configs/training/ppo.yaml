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
# - a shorter horizon, on the benchmark's 64 held-out episodes at 6 M steps (success, median
#   final error): gamma 0.99 0.938 and 0.019 m (seed 0); 0.98 0.984 and 0.020 m (seed 0), 0.969
#   and 0.022 m (seed 1); 0.95 0.984 and 0.023 m (seed 0). The misses at 0.99 are goals near the
#   base that the arm reaches with its elbow folded (q2 near +-2.5 rad) and then drifts away from.
#   A distance weight of 3 instead of 1: 0.938 and 0.017 m at 0.99, 0.984 and 0.024 m at 0.98.
# - paying the bonus closer to the goal than the 0.05 m success criterion (training env only:
#   every evaluation uses 0.05 m), seed 0, gamma 0.98: within 0.03 m 0.953 and 0.010 m; within
#   0.04 m 0.953 and 0.007 m, with a bonus of 3 instead of 2 1.000 and 0.014 m; within 0.04 m at
#   gamma 0.95, bonus 2: 0.969 and 0.014 m.
armgym/Reach-v0:
  n_envs: 512
  n_steps: 32
  batch_size: 4096
  n_epochs: 10
  learning_rate: 0.001
  gamma: 0.98
  use_sde: true
  sde_sample_freq: 8
  target_kl: 0.02
  policy_kwargs: {net_arch: [128, 128], log_std_init: -2.0}
  env_kwargs: {success_tolerance: 0.04, reward_weights: {success: 3.0}}
# The PUMA 560 and the Panda learn Reach with the env's joint position control (the action is a
# joint target inside the limits, held by the env's inner PD loop; the policy must learn the
# gravity offsets), not with torques. Measured on the benchmark's 64 held-out episodes, seed 0:
# PUMA, torques, 10 M steps: 0.45 (saturating its torques); position control 0.62 at 3 M, 0.73
# at 10 M (held-out success while training 0.50 at 3 M, then 0.67 to 0.73 from 5 M to 9 M); the
# Panda with position control 0.77 at 10 M. Velocity control (0.02 at 3 M) and position targets
# relative to the current q (q + 0.2 a: 0.02 at 5 M) do not learn: at a zero action the arm
# falls under gravity. With position control, 256 x 256 networks: 0.05 at 4 M; an initial
# log std of -3.5: 0.00 at 5 M; a learning rate of 3e-4: 0.44 to 0.56 from 5 M to 8 M steps
# (training evaluations). A trained policy refuses an env with another control mode or gravity
# compensation: evaluate it with `armgym evaluate --control position --gravity-compensation` (a
# sweep evaluates it with the actuation it learned with).
# With the two-link arm's newer Reach setting (gamma 0.98, bonus 3 within 0.04 m), 10 M steps,
# seed 0: PUMA 0.672 (median final error 0.026 m), Panda 0.797 (0.020 m); so both keep this one.
# Gravity compensation (g(q) added to the PD law, `gravity_compensation: true`): without it the
# arm settles where K_P (q* - q) = g(q), which puts the tool 3.7 cm (PUMA) and 14 cm (Panda) from
# where q* would, median over 256 random poses, against a 5 cm success criterion. With it, seed 0,
# 10 M steps: PUMA 0.781 (median final error 0.026 m; held-out success while training 0.81 at
# 5 M), Panda 0.828 (0.028 m). Tried with it on the PUMA, seed 0: the two-link setting 0.609;
# gamma 0.99 with the bonus 3 within 0.04 m 0.656; 64-step rollouts (batch 8192) 0.750; velocity
# control 0.00 (at most 0.06 in the training evaluations: it still does not learn). The Panda
# with the two-link setting: 0.828, median 0.019 m but a mean of 0.066 m. `armgym sweep arms` (5 seeds, 10 M steps): PUMA IQM 0.667
# [0.604, 0.750], Panda 0.823 [0.766, 0.854], both still rising; the five Panda runs resumed to
# 15 M steps: 0.880 [0.854, 0.901] (every seed 0.844 to 0.906). The sweep again on another VM,
# the Panda trained 15 M steps in one go: PUMA 0.589 [0.479, 0.766] (seeds 0.828, 0.641, 0.453,
# 0.531, 0.594), Panda 0.859 [0.792, 0.917] (0.766, 0.844, 0.938, 0.859, 0.875; seed 0 0.719 at
# 10 M): a seed's number does not carry over to another machine, the IQM roughly does.
# The PUMA's friction: at rest a joint of the PD loop stays put while |K_P (q* - q)| <= F_c, and
# at the default 10 rad/s that dead band is 0.024 to 0.068 rad per joint (waist F_c = 26 N m).
# Commanding each goal's own joint positions (the policy that knows the answer) reaches only
# 0.73 of the 64 held-out goals (median 4.0 cm); with `pd_bandwidth: 20` 1.00 (8.6 mm); so the
# trained 0.78 had learnt to overshoot. Trained with `pd_bandwidth: 20`, seed 0, 10 M steps: 0.750
# (median 0.028 m), no better: 14 of its 18 misses (one block of 64) are goals 0.15 to 0.19 m
# from the base axis (the shoulder offset keeps the tool 0.15 m from it), with the elbow folded
# (q3 near 2 rad) close to the shoulder; the trained policy never reaches them. Targets relative
# to the current q (q + 0.2 a) with the compensation: 0.00 at 2 M; their torque K_P 0.2 a shrinks
# with the action and cannot beat the waist's friction near the goal (a J^T e feedback law on
# them: 0.13 of the goals). 256 x 256 networks with the compensation: 0.05 at 3 M (stopped), as
# without it.
# The budget is what the PUMA lacked: the arms sweep's five 10 M runs (IQM 0.589, every seed
# still rising) resumed with this section unchanged, on the benchmark's 64 held-out episodes:
# 20 M 0.766 [0.661, 0.854], 30 M 0.818 [0.745, 0.859] (seeds 0.875, 0.828, 0.719, 0.797, 0.828;
# median final error IQM 30 mm); seed 0 stays at 0.875 from 20 M on. Trained 30 M in one go
# (the arms sweep's PUMA half): 0.818 [0.760, 0.901] (0.922, 0.781, 0.750, 0.812, 0.859), the IQM
# flat at 0.78 to 0.83 from 16 M on.
# The Panda's five 15 M runs (IQM 0.859 [0.792, 0.917]) resumed to 20 M: 0.906 [0.833, 0.943],
# every seed 0.812 or more.
# What the PUMA's misses were, and what took the margin (measured on 512 held-out episodes, seeds
# 3 000 000 on, beside the sweep's 64: a seed's number here moves by about 0.02, there by 0.06).
# Seed 2's 30 M run (0.750 on the 64) reached 0.750 on the 512. Its misses were not near misses:
# 82 % ended more than 0.1 m from the goal (median 0.28 m), the arm at rest (the last 50 steps
# moved each joint a median 0.04 rad at most) where the policy's target met the arm's pose. They
# grew with the waist travel the goal asked (success 0.88 below 1 rad, 0.51 beyond 4 rad) and near
# the shoulder singularity (the goal within 0.1 m of the plane through the base axis along the
# shoulder offset: 0.49 to 0.55 of those goals).
# - A learning rate lowered for the last steps: seed 2's 30 M run continued 4 M steps at 2e-4
#   gave 0.748, at the 1e-3 it trained with 0.758.
# - The precision term w exp(-|goal - p| / 0.01 m), as Track's; seed 0, 10 M steps. This section
#   as it was gave 0.812 (median final error 26 mm). With w = 1: 0.818 (19 mm); w = 3: 0.781
#   (14 mm). It buys the last centimetre, not the goals missed by decimetres. With pd_bandwidth
#   20 and w = 1: 0.729.
# - `control: position_increment` (the action moves the target, and the policy observes q* - q):
#   0.021 at 10 M, with most updates stopped by the KL limit after one epoch. With target_kl 0.05
#   and an initial log std of -1: 0.295. That run reached 0.65 to 0.71 of the goals near the
#   singularity, where absolute targets do worst, but only 0.05 of the far goals: it had not yet
#   learnt to travel. Stopped there (40 k env steps/s against 70 k).
# - 256 x 256 networks at a learning rate of 3e-4, with w = 1, 10 M steps: seed 0 0.850 (median
#   13 mm), seed 1 0.885 (14 mm), seed 2 0.816 (17 mm). The same seeds in the old section's 30 M
#   runs: 0.922, 0.781 and 0.750 on the 64. This section now trains so; each 10 M steps takes
#   about 7 min here, 2.8x the 128 x 128 network's wall time. The arms sweep's PUMA half with it,
#   5 seeds, 15 M steps in one go: IQM 0.865 [0.818, 0.875] (0.859, 0.875, 0.859, 0.797, 0.875),
#   median final error IQM 10.6 mm; with the old section at 30 M 0.818 [0.760, 0.901] and 29 mm.
armgym/Reach-v0@puma560:  # as measured above and below: gamma 0.99, bonus 2, 256 x 256 at 3e-4
  gamma: 0.99
  learning_rate: 0.0003
  policy_kwargs: {net_arch: [256, 256], log_std_init: -2.0}
  env_kwargs:
    control: position
    gravity_compensation: true
    success_tolerance: 0.05
    reward_weights: {success: 2.0, precision: 1.0}
armgym/Reach-v0@panda:
  gamma: 0.99
  env_kwargs:
    control: position
    gravity_compensation: true
    success_tolerance: 0.05
    reward_weights: {success: 2.0}
# Track with the same setting and the success bonus (2 while within the 0.05 m tolerance).
# Measured on the benchmark's 64 held-out episodes, seed 0, RMS tracking error mean / median over
# episodes: without the bonus 1.5 M steps gave 0.123 m IQM over 5 seeds, and 6 M steps no better
# (0.154 / 0.129 m: the error settles at about 0.1 m within 20 steps and stays); with the bonus
# 0.072 / 0.025 m at 1.5 M, 0.067 / 0.031 m at 3 M, 0.063 / 0.030 m at 6 M (success 0.78 to
# 0.80). A training tolerance of 0.02 m for the bonus: 0.082 / 0.032 m at 3 M. (Before target_kl,
# with gSDE noise drawn once per rollout: a median of 0.063 m at 1.5 M; plain Gaussian noise 0.92 m.)
# A shorter horizon (seed 0, 1.5 M steps, mean / median / success): gamma 0.99 0.072 / 0.025 m /
# 0.78; 0.95 0.053 / 0.023 m / 0.88; 0.9 0.107 / 0.020 m / 0.83 (some episodes leave the path for
# good). 0.95 at 6 M steps: 0.099 / 0.040 m. An initial log std of -3: 0.080 / 0.059 m; a tracking
# weight of 5: 0.078 / 0.038 m; the env's joint position control: 0.158 / 0.048 m.
# Past the 0.05 m bonus only the linear term's slope asks for more precision (seed 0, 1.5 M
# steps, median / mean: 0.0225 / 0.053 m); the precision term w exp(-e / 0.01 m) does (w 1:
# 0.0154 / 0.049 m, seed 1 0.0154; scale 0.005 m 0.0166; -log(1 + e / 0.005) 0.0166; a 256 x 256
# net 0.0154; the tool's velocity error r_dot - J qd as an extra observation 0.0181; w 3 0.0197,
# and at w 3 without the success bonus 0.0216, without the control penalty 0.0147, gamma 0.99
# 0.0241). With it, longer training pays:
# 3 M 0.012 m, 6 M 0.0102 m (seed 1 0.0076), but 15 M 0.0254 m (effort up from 0.14 to 0.19);
# at 6 M a learning rate of 3e-4 instead of 1e-3: 0.0048 / 0.074 m, success 0.86; target_kl
# 0.01 instead: 0.0328 m. The Track sweep (configs/sweeps/track.yaml), 5 seeds, this section:
# 6 M steps IQM 0.0050 m [0.0046, 0.0063] (seeds 0.0046 to 0.0069), 10 M 0.0039 m [0.0036,
# 0.0042] (seeds 0.0035 to 0.0043; clik_ct 0.0035 m), success 0.82 against clik_ct's 0.94.
# The best at 1.5 M, weight 3 without the control penalty, at 10 M (seed 0): 0.0022 m, success
# 0.80; so this section trains with it. The Track sweep with it: IQM 0.0023 m [0.0021, 0.0027]
# (seeds 0.0021 to 0.0028), 0.66x clik_ct's, success 0.80, mean 0.101 m (clik_ct 0.023 m).
armgym/Track-v0:
  n_envs: 512
  n_steps: 32
  batch_size: 4096
  n_epochs: 10
  learning_rate: 0.0003
  gamma: 0.95
  use_sde: true
  sde_sample_freq: 8
  target_kl: 0.02
  policy_kwargs: {net_arch: [128, 128], log_std_init: -2.0}
  env_kwargs: {reward_weights: {success: 2.0, precision: 3.0, control: 0.0}}
# A residual on a Track controller (`armgym train --residual clik_ct:0.3`; this section updates
# the one above for residual runs). Measured on the benchmark's 64 held-out episodes, seed 0, a
# residual on clik_ct with a 30 % wrong model; the median over the episodes of the RMS tracking
# error (the controller alone 0.0201 m, with the exact model 0.0035 m):
# - with the Track section as it is (success bonus, control penalty, gamma 0.99, bound 0.25),
#   1.5 M steps: 0.028 m, worse than the controller. The bonus is paid on nearly every step the
#   controller already follows, and the penalty is on the controller's whole torque;
# - without bonus and penalty: 0.0168 m; bound 0.1 of the torque limits: 0.0114 m; with an
#   initial log std of -3 as well: 0.0095 m (3 M steps 0.0096, learning rate 3e-4 0.0094; the
#   controller's action as an extra observation, bound 0.25: 0.0125 m);
# - a shorter horizon is what lets it learn the correction (bound 0.1, 1.5 M steps): gamma 0.95
#   0.0071 m, 0.9 0.0066 m, 0.8 0.0071 m;
# - gamma 0.9, 0.75 M steps (half of PPO's Track budget), by bound: 0.1 0.0078 m, 0.2 0.0059 m,
#   0.25 0.0053 m, 0.35 0.0049 m (success 0.938, the exact controller's), 0.5 0.0050 m; 0.35 at
#   1.5 M steps 0.0045 m. At 0.35 with the initial log std -2: 0.0057 m (success 0.922); with
#   the success bonus and the control penalty back: 0.0300 m.
armgym/Track-v0+residual:  # the learning rate as measured above (from scratch: 3e-4)
  learning_rate: 0.001
  gamma: 0.9
  residual_scale: 0.35
  policy_kwargs: {net_arch: [128, 128], log_std_init: -3.0}
  env_kwargs: {reward_weights: {success: 0.0, control: 0.0}}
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
