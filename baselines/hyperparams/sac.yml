# RL Zoo hyperparameters for SAC on ComPush (see ppo.yml for the command).
ComPush-v0: &compush-sac
  n_timesteps: !!float 5e5
  policy: 'MlpPolicy'
  learning_starts: 1000
  gamma: 0.999
  learning_rate: !!float 3e-4

ComPushLab-v0:
  <<: *compush-sac
