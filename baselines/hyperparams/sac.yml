# RL Zoo hyperparameters for SAC on ComPush, one entry per training id (see ppo.yml for the
# command, and for why the discount, the exploration noise and the rotation penalty are what
# they are). The v1 and v2 entries are baselines/train_sb3.py --algo sac's recipe: one env,
# learning from step 1000, the step size constant, gSDE with log std -5, the rotation penalty.
# The v1 board's SAC rows trained 100k steps; the v2 entries ask for 300k.
# The v0 entries are the settings of the v0 runs (decision every 0.25 s), kept as published.
ComPush-v0: &compush-v0-sac
  n_timesteps: !!float 5e5
  policy: 'MlpPolicy'
  env_kwargs:
    timing:
      dt_control: 0.25
  learning_starts: 1000
  gamma: 0.995
  learning_rate: !!float 3e-4
  use_sde: True
  sde_sample_freq: -1
  policy_kwargs: "dict(log_std_init=-5)"

ComPushLab-v0:
  <<: *compush-v0-sac

ComPush-v1: &compush-v1-sac
  n_timesteps: !!float 1e5
  policy: 'MlpPolicy'
  normalize: "dict(norm_obs=False, norm_reward=True)"
  vec_env_wrapper:
    - compush.integrations.sb3_wrappers.RotationPenalty:
        weight: 0.1
  learning_starts: 1000
  batch_size: 512
  gamma: 0.995
  learning_rate: !!float 3e-4
  use_sde: True
  sde_sample_freq: -1
  policy_kwargs: "dict(log_std_init=-5)"

ComPushLab-v1:
  <<: *compush-v1-sac
ComPushUnseen-v1:
  <<: *compush-v1-sac
# The v2 entries are the recipe of the v2 boards' SAC rows (docs/results/v2/heading-progress):
# 8 envs (one update of a 256-transition minibatch per 8 transitions), 64x64 networks (SB3's
# 256x256 made the updates most of the time on two cores), the step size annealed as in
# train_sb3.py, on the fast friction tier, in heading increments of 0.5 deg with gSDE's noise
# redrawn every step, and the training-only heading-progress reward (see ppo.yml), 300k steps.
ComPush-v2: &compush-sac
  <<: *compush-v1-sac
  n_timesteps: !!float 3e5
  n_envs: 8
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
  batch_size: 256
  learning_rate: lin_3e-4
  sde_sample_freq: 1
  policy_kwargs: "dict(log_std_init=-4, net_arch=[64, 64])"
ComPushLab-v2:
  <<: *compush-sac
ComPushUnseen-v2:
  <<: *compush-sac
ComPushLabUnseen-v2:
  <<: *compush-sac
