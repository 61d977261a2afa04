# rl-zoo3's hyperparameter file of the family 'residual-dfgp-ppo', generated from
# benchmarks/rl/hyperparams/ppo.yml [residual-dfgp-ppo] by
#   auv-bench train-rl --conf-file benchmarks/rl/hyperparams/ppo.yml --family residual-dfgp-ppo --export-zoo OUT
# (edit the family file, not this one). Train with rl-zoo3 (rl-zoo3's evaluation and
# torch threads set as train-rl's, benchmarks/rl/zoo.py):
#   python -m rl_zoo3.train --algo ppo --env auv_bench/BlueROV2Train-v1 --gym-packages auv_gym --conf-file OUT --seed 0 --num-threads 1 --eval-freq -1
auv_bench/BlueROV2Train-v1:
  n_timesteps: 500000
  n_envs: 4
  policy: MlpPolicy
  normalize: {norm_obs: true, norm_reward: false}
  env_kwargs:
    slots: 4
    scenes: [water, water, pool, replica]
    sensors: [ideal, bluerov2]
    dofs: [4]
    extras: []
    alive_bonus: 1.0
    frame_stack: 1
    residual: df-gp
  n_steps: 1024
  batch_size: 256
