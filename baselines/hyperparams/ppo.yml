# RL Zoo hyperparameters for ComPush (python -m rl_zoo3.train --algo ppo --env ComPush-v0
#   --gym-packages compush -conf baselines/hyperparams/ppo.yml). Episodes are long (about
# 1500 control steps at 50 Hz) and the reward is sparse, so rollouts are long and gamma high.
ComPush-v0: &compush-ppo
  n_envs: 8
  n_timesteps: !!float 1e6
  policy: 'MlpPolicy'
  n_steps: 256
  batch_size: 256
  gamma: 0.999
  gae_lambda: 0.95
  n_epochs: 10
  ent_coef: 0.0
  learning_rate: !!float 3e-4
  clip_range: 0.2

ComPushLab-v0:
  <<: *compush-ppo
