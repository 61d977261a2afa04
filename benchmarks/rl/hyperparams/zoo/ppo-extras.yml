# rl-zoo3's hyperparameter file of the family 'ppo-extras', generated from
# benchmarks/rl/hyperparams/ppo.yml [ppo-extras] by
#   auv-bench train-rl --conf-file benchmarks/rl/hyperparams/ppo.yml --family ppo-extras --export-zoo OUT
# (edit the family file, not this one). Train with rl-zoo3 (rl-zoo3's evaluation and
# torch threads set as train-rl's, benchmarks/rl/zoo.py):
#   python -m rl_zoo3.train --algo ppo --env auv_bench/BlueROV2Train-v1 --gym-packages auv_gym --conf-file OUT --seed 0 --num-threads 1 --eval-freq -1
auv_bench/BlueROV2Train-v1:
  n_timesteps: 2000000
  n_envs: 2
  policy: MlpPolicy
  normalize: {norm_obs: true, norm_reward: false}
  env_kwargs:
    slots: 2
    scenes: [water]
    sensors: [ideal]
    dofs: [4]
    extras: [disturbance, acceleration, action]
    alive_bonus: 1.0
    frame_stack: 1
    residual: null
  n_steps: 1024
  batch_size: 256
