# Residual RL against the controller it corrects: PPO (configs/training/ppo.yaml) learning a
# residual on CLIK + PD with a 30 % wrong model, 5 seeds x 0.5 M env steps on two-link Reach,
# beside that controller with the exact and the wrong model, on the benchmark's 64 held-out
# episodes. `armgym sweep residual` (local, 2 cores: about 5 minutes); keys:
# armgym.agents.sweep_config. Measured: every seed reaches every goal (the wrong-model
# controller 0.906; PPO from scratch 0.979 after 6 M steps in `armgym sweep benchmark`), final
# error IQM 0.0094 m [0.0087, 0.0107] against the wrong-model controller's 0.0251 m.
name: residual
envs:
  armgym/Reach-v0: {}
robots: [two_link_planar]
agents:
  - {name: ppo_residual_clik_pd_0.3, algo: ppo, residual: "clik_pd:0.3"}
  - clik_pd
model_errors: [0.0, 0.3]
seeds: [0, 1, 2, 3, 4]
budget:
  timesteps: 500000
  eval_every: 100000
evaluation:
  seeds: [1000000, 1001000, 1002000, 1003000]
  episodes: 16
resources: {cpus_per_trial: 2, max_concurrent: 1}
retries: {max_failures: 2}
report: {reps: 10000, seed: 0}
