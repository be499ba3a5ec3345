# RL Zoo hyperparameters for ComPush (python -m rl_zoo3.train --algo ppo --env ComPush-v0
#   --gym-packages compush -conf baselines/hyperparams/ppo.yml), the settings of the v0 runs of
# baselines/train_sb3.py (with --dt-control 0.25) but for its training-only rotation penalty (the zoo trains on the
# env's reward alone; at 600k steps that converged 1.45 of 2 phases, against 2 of 2 with it).
# The agent decides every 0.25 s (the physics step stays 0.01 s): at the id's 0.02 s an episode
# is up to 12 000 decisions. The exploration noise is small and state-dependent (gSDE) because
# the stop rule accepts a line only when the heading holds within 0.5 deg for 3 s.
ComPush-v0: &compush-ppo
  n_envs: 8
  n_timesteps: !!float 1e6
  policy: 'MlpPolicy'
  env_kwargs:
    timing:
      dt_control: 0.25
  normalize: "dict(norm_obs=False, norm_reward=True)"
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

ComPushLab-v0:
  <<: *compush-ppo
