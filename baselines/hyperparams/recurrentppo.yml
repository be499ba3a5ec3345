# RL Zoo hyperparameters for RecurrentPPO (sb3-contrib, --algo ppo_lstm) on ComPush, one entry
# per training id: the search needs memory of its bounds, which an LSTM policy can keep. See
# ppo.yml for the command and for why the discount, the exploration noise and the rotation
# penalty are what they are; the v1 entries are baselines/train_sb3.py
# --algo recurrent-ppo's recipe (PPO's, with SB3-contrib's LSTM policy).
# The v0 entries are the settings of the v0 runs (decision every 0.25 s), kept as published.
ComPush-v0: &compush-v0-lstm
  n_envs: 8
  n_timesteps: !!float 1e6
  policy: 'MlpLstmPolicy'
  env_kwargs:
    timing:
      dt_control: 0.25
  normalize: "dict(norm_obs=False, norm_reward=True)"
  n_steps: 512
  batch_size: 512
  gamma: 0.995
  learning_rate: lin_3e-4
  use_sde: True
  sde_sample_freq: -1
  policy_kwargs: "dict(log_std_init=-5)"

ComPushLab-v0:
  <<: *compush-v0-lstm

ComPush-v1: &compush-lstm
  n_envs: 8
  n_timesteps: !!float 1e6
  policy: 'MlpLstmPolicy'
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
  use_sde: True
  sde_sample_freq: -1
  policy_kwargs: "dict(log_std_init=-5)"

ComPushLab-v1:
  <<: *compush-lstm
ComPushUnseen-v1:
  <<: *compush-lstm
# The v2 entries are ppo.yml's v2 recipe (the fast tier for training, heading increments, gSDE's
# noise redrawn every step, the heading-progress reward) with the LSTM policy. No board has a
# RecurrentPPO row yet: the v2 boards' memory agent is PPO on 4 stacked observations
# (ppo-framestack.yml).
ComPush-v2: &compush-v2-lstm
  <<: *compush-lstm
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
  <<: *compush-v2-lstm
ComPushUnseen-v2:
  <<: *compush-v2-lstm
ComPushLabUnseen-v2:
  <<: *compush-v2-lstm
