# rl-zoo3's hyperparameter file of the family 'sac', generated from
# benchmarks/rl/hyperparams/sac.yml [sac] by
#   auv-bench train-rl --conf-file benchmarks/rl/hyperparams/sac.yml --family sac --export-zoo OUT
# (edit the family file, not this one). Train with rl-zoo3 (rl-zoo3's evaluation and
# torch threads set as train-rl's, benchmarks/rl/zoo.py):
#   python -m rl_zoo3.train --algo sac --env auv_bench/BlueROV2Train-v1 --gym-packages auv_gym --conf-file OUT --seed 0 --num-threads 1 --eval-freq -1
auv_bench/BlueROV2Train-v1:
  n_timesteps: 150000
  n_envs: 4
  policy: MlpPolicy
  normalize: {norm_obs: true, norm_reward: false}
  env_kwargs:
    slots: 4
    scenes: [water, water, pool, replica]
    sensors: [ideal, bluerov2]
    dofs: [4]
    extras: [disturbance, acceleration, action]
    alive_bonus: 1.0
    frame_stack: 1
    residual: null
  learning_rate: 0.00073
  buffer_size: 300000
  batch_size: 256
  gamma: 0.98
  tau: 0.02
  learning_starts: 10000
  use_sde: true
  policy_kwargs:
    log_std_init: -3.0
    net_arch: [256, 256]
  train_freq: 4
  gradient_steps: 8
