# RL Zoo hyperparameters for SAC on ComPush (see ppo.yml for the command and for why the
# decision period, the discount and the exploration noise are what they are).
ComPush-v0: &compush-sac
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
  <<: *compush-sac
