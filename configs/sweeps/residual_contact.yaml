# Residual RL on Contact, the demo's Contact agent: PPO (configs/training/ppo.yaml's
# armgym/Contact-v0 section) learning a residual on the force controller `force_ct` with a 30 %
# wrong model, 5 seeds x 1.5 M env steps on the two-link arm (the demo's budget), beside that
# controller and the motion controller `osc_ct` (which ignores the force) with the exact and the
# wrong model, on the benchmark's 64 held-out episodes. The headline metric is the median over
# the episodes of the RMS normal-force error; the position error along the surface is
# rms_error. `armgym sweep residual_contact` (local, 2 cores: 13.5 minutes here); keys:
# armgym.agents.sweep_config. Measured: median RMS force error IQM 2.18 N [2.01, 2.49] (seeds
# 1.98, 2.08, 2.19, 2.60, 2.26 N) against force_ct's 3.78 N (exact model) and 9.52 N (wrong);
# along the surface 15 mm [14, 17] (force_ct 0.04 and 7 mm); success 0.849 [0.823, 0.870]
# against 0.922 and 0.875; osc_ct 20.0 N (no force held).
name: residual_contact
envs:
  armgym/Contact-v0: {}
robots: [two_link_planar]
agents:
  - {name: ppo_residual_force_ct_0.3, algo: ppo, residual: "force_ct:0.3"}
  - force_ct
  - osc_ct
model_errors: [0.0, 0.3]
seeds: [0, 1, 2, 3, 4]
budget:
  timesteps: 1500000
  eval_every: 500000
evaluation:
  seeds: [1000000, 1001000, 1002000, 1003000]
  episodes: 16
resources: {cpus_per_trial: 2, max_concurrent: 1}
retries: {max_failures: 2}
report: {reps: 10000, seed: 0}
