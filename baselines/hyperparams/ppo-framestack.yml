# RL Zoo hyperparameters for the memory agent on ComPush: PPO on the last 4 observations
# (RL Zoo's frame_stack: SB3's VecFrameStack, as train_sb3.py --frame-stack 4), one entry per
# training id:
#   python -m rl_zoo3.train --algo ppo --env ComPushLab-v2 --gym-packages compush \
#       -conf baselines/hyperparams/ppo-framestack.yml
# The v2 entries are the recipe of the v2 boards' frame-stacked PPO rows
# (docs/results/v2/heading-progress): ppo.yml's v2 recipe on 4 stacked observations. The v1
# entries are ppo.yml's v1 recipe on 4 stacked observations; no v1 board has a row of it.
ComPush-v1: &compush-fs-ppo
  n_envs: 8
  n_timesteps: !!float 1e6
  policy: 'MlpPolicy'
  normalize: "dict(norm_obs=False, norm_reward=True)"
  vec_env_wrapper:
    - compush.integrations.sb3_wrappers.RotationPenalty:
        weight: 0.1
  n_steps: 512
  batch_size: 512
  gamma: 0.995
  gae_lambda: 0.95
  n_epochs: 10
  ent_coef: 0.0
  learning_rate: lin_3e-4
  clip_range: 0.2
  use_sde: True
  sde_sample_freq: -1
  policy_kwargs: "dict(log_std_init=-5)"
  frame_stack: 4

ComPushLab-v1:
  <<: *compush-fs-ppo
ComPushUnseen-v1:
  <<: *compush-fs-ppo

ComPush-v2: &compush-v2-fs-ppo
  <<: *compush-fs-ppo
  env_kwargs:
    floor:
      tier: fast
  vec_env_wrapper:
    - compush.integrations.sb3_wrappers.HeadingProgress:
        weight: 1.0
    - compush.integrations.sb3_wrappers.RotationPenalty:
        weight: 0.1
    - compush.integrations.sb3_wrappers.HeadingIncrements:
        increment_deg: 0.5
  sde_sample_freq: 1
  policy_kwargs: "dict(log_std_init=-4)"

ComPushLab-v2:
  <<: *compush-v2-fs-ppo
ComPushUnseen-v2:
  <<: *compush-v2-fs-ppo
ComPushLabUnseen-v2:
  <<: *compush-v2-fs-ppo
