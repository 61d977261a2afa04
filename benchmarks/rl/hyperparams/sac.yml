# SAC training setups, one entry per family, in rl-zoo3's layout (see ppo.yml). The
# arguments are rl-zoo3's tuned pybullet-defaults (hyperparams/sac.yml, commit 00128b5) with
# SB3's default network size and 8 gradient steps per 4 steps of the 4 envs (the shipped
# family's, results/rl/README.md).

sac:  # rl-sac: seeds 0, 100, 200; the median seed ships
  n_timesteps: 150000
  n_envs: 4
  policy: MlpPolicy
  normalize: {norm_obs: true, norm_reward: false}
  learning_rate: 0.00073
  buffer_size: 300000
  batch_size: 256
  gamma: 0.98
  tau: 0.02
  learning_starts: 10000
  use_sde: true
  policy_kwargs: {log_std_init: -3.0, net_arch: [256, 256]}
  train_freq: 4
  gradient_steps: 8
  training_env:
    scenes: [water, water, pool, replica]
    sensors: [ideal, bluerov2]
    extras: [disturbance, acceleration, action]
    alive_bonus: 1.0

residual-sac:  # a residual on the nominal MPC (controllers.residual)
  n_timesteps: 150000
  n_envs: 4
  policy: MlpPolicy
  normalize: {norm_obs: true, norm_reward: false}
  learning_rate: 0.00073
  buffer_size: 300000
  batch_size: 256
  gamma: 0.98
  tau: 0.02
  learning_starts: 10000
  use_sde: true
  policy_kwargs: {log_std_init: -3.0, net_arch: [256, 256]}
  train_freq: 4
  gradient_steps: 8
  training_env:
    scenes: [water, water, pool, replica]
    sensors: [ideal, bluerov2]
    alive_bonus: 1.0
    residual: no-gp
