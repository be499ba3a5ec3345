# RL Zoo hyperparameters for RecurrentPPO (sb3-contrib) on ComPush: the search needs memory of
# the bounds, which an LSTM policy can keep. See ppo.yml for the command (--algo ppo_lstm) and
# for why the decision period, the discount and the exploration noise are what they are.
ComPush-v0: &compush-lstm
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
  <<: *compush-lstm
