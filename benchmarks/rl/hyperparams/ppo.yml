# PPO training setups, one entry per family, in rl-zoo3's layout (hyperparams/ppo.yml of
# DLR-RM/rl-baselines3-zoo): rl-zoo3's own keys (n_timesteps, n_envs, policy, normalize,
# frame_stack), then stable-baselines3's PPO arguments; `training_env` holds what only
# `auv-bench train-rl` knows, the training env's layout (benchmarks/rl/train.py).
#   auv-bench train-rl --conf-file benchmarks/rl/hyperparams/ppo.yml --family ppo --seed S
# gives the command of the shipped family's seeds (results/rl/README.md); train.json names
# this file and its SHA-256.

ppo:  # rl-ppo: seeds 0, 100, 200; the median seed (100) ships
  n_timesteps: 1000000
  n_envs: 4
  policy: MlpPolicy
  normalize: {norm_obs: true, norm_reward: false}
  frame_stack: 4
  n_steps: 1024
  batch_size: 256
  training_env:
    scenes: [water, water, pool, replica]
    sensors: [ideal, bluerov2]
    alive_bonus: 1.0

ppo-extras:  # rl-ppo-extras: open water only, one seed (0)
  n_timesteps: 2000000
  n_envs: 2
  policy: MlpPolicy
  normalize: {norm_obs: true, norm_reward: false}
  n_steps: 1024
  batch_size: 256
  training_env:
    extras: [disturbance, acceleration, action]
    alive_bonus: 1.0

residual-ppo:  # a residual on the nominal MPC (controllers.residual); no frame stack
  n_timesteps: 1000000
  n_envs: 4
  policy: MlpPolicy
  normalize: {norm_obs: true, norm_reward: false}
  n_steps: 1024
  batch_size: 256
  training_env:
    scenes: [water, water, pool, replica]
    sensors: [ideal, bluerov2]
    alive_bonus: 1.0
    residual: no-gp

residual-dfgp-ppo:  # a residual on DF-GP, the best learner (issue #40 item 2); seeds 0, 100, 200
  # 500k steps: the residual on no-gp had 97-103 % of its 1M gain over its base by 500k
  # (results/rl/seeds/residual-ppo-seed*/training.csv), and DF-GP in the loop costs about
  # 1.5x per step (results/perf_rl_residual.md)
  n_timesteps: 500000
  n_envs: 4
  policy: MlpPolicy
  normalize: {norm_obs: true, norm_reward: false}
  n_steps: 1024
  batch_size: 256
  training_env:
    scenes: [water, water, pool, replica]
    sensors: [ideal, bluerov2]
    alive_bonus: 1.0
    residual: df-gp
