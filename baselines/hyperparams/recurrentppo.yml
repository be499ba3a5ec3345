# RL Zoo hyperparameters for RecurrentPPO (sb3-contrib) on ComPush: the search needs memory of
# the bounds, which an LSTM policy can keep. See ppo.yml for the command (--algo ppo_lstm).
ComPush-v0: &compush-lstm
  n_envs: 8
  n_timesteps: !!float 1e6
  policy: 'MlpLstmPolicy'
  n_steps: 256
  batch_size: 256
  gamma: 0.999
  learning_rate: !!float 3e-4

ComPushLab-v0:
  <<: *compush-lstm
