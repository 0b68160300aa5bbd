# The README's benchmark as a sweep: the default agent (PPO, configs/training/ppo.yaml) trained
# with 5 seeds on Reach (the demo's 6 M steps) and Track (10 M, the Track sweep's: at the demo's
# 1.5 M it does not yet follow within 1.5x computed torque), beside the analytic baselines with
# the exact and a 30 % wrong model (the iLQR planner `mpc` among them), all on the same 64
# held-out episodes per env. On Track the headline is the median over the episodes of the RMS error.
# `armgym sweep benchmark` (local, 2 cores: 22 minutes here with Track at 1.5 M; about 15 more at
# 10 M); keys: armgym.agents.sweep_config.
name: benchmark
envs:
  armgym/Reach-v0: {}
  armgym/Track-v0: {}
robots: [two_link_planar]
agents: [ppo, mpc, osc_ct, clik_ct, clik_pd, pd_gravity]
model_errors: [0.0, 0.3]
seeds: [0, 1, 2, 3, 4]
budget:
  timesteps: {armgym/Reach-v0: 6000000, armgym/Track-v0: 10000000}
  eval_every: 500000
evaluation:
  seeds: [1000000, 1001000, 1002000, 1003000]
  episodes: 16
resources: {cpus_per_trial: 2, max_concurrent: 1}
retries: {max_failures: 2}
report: {reps: 10000, seed: 0}
