# A sweep that finishes in a minute or two on a laptop: PPO with two seeds beside PD + gravity on
# Reach, to try `armgym sweep` (and a cluster's set-up) before a real one.
name: smoke
envs:
  armgym/Reach-v0: {max_episode_steps: 50}
robots: [two_link_planar]
agents:
  - {name: ppo, algo: ppo, hyperparameters: {n_envs: 16, n_steps: 32, batch_size: 256, n_epochs: 2}}
  - pd_gravity
seeds: [0, 1]
budget: {timesteps: 4096, eval_every: 2048}
evaluation: {seeds: [1000000], episodes: 8}
resources: {cpus_per_trial: 1}
retries: {max_failures: 1}
report: {reps: 1000}
