# RL Zoo hyperparameters for PPO on ComPush, one entry per training id:
#   python -m rl_zoo3.train --algo ppo --env ComPushLab-v2 --gym-packages compush \
#       -conf baselines/hyperparams/ppo.yml
# The v1 and v2 entries are the recipe of baselines/train_sb3.py's defaults, which made the
# boards' PPO rows: 8 envs, rollouts of 512 decisions at the env's own 0.02 s, gamma 0.995,
# a linearly annealed step size, small state-dependent exploration noise (gSDE, log std -5:
# the stop rule accepts a line only when the heading holds within 0.5 deg for 3 s), rewards
# normalised, observations not, and the training-only rotation penalty (0.1 per radian turned,
# compush.integrations.sb3_wrappers.RotationPenalty; the evaluation scores the env's own reward).
# The unseen ids train on the family's train split and are scored on its test id.
#
# The v0 entries are the settings of the v0 runs (decision every 0.25 s, no rotation penalty;
# at 600k steps that converged 1.45 of 2 phases, against 2 of 2 with it), kept as published.
ComPush-v0: &compush-v0-ppo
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
  <<: *compush-v0-ppo

ComPush-v1: &compush-ppo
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

ComPushLab-v1:
  <<: *compush-ppo
ComPushUnseen-v1:
  <<: *compush-ppo

# The v2 entries are the recipe of the v2 grid with the heading-progress reward
# (docs/results/v2/heading-progress): the v1 recipe, trained on the fast friction tier (scored on
# the registered one), acting in heading increments of at most 0.5 deg a decision
# (compush.integrations.sb3_wrappers.HeadingIncrements, outermost as in train_sb3.py), with
# gSDE's noise redrawn every step and an initial log std of -4 (noise drawn once per rollout
# integrates, under increments, into a heading that never holds still), and the training-only,
# privileged heading-progress reward (HeadingProgress, innermost: each decision's progress of the
# heading towards the line through the true CoM; docs/protocol.md, section 11). The runs also
# kept each run's best checkpoint on its curve suite (train_sb3.py --keep-best true, on the
# training id); RL Zoo's own evaluation (--eval-freq, --eval-episodes) saves a best_model.zip the
# same way. The first v2 grid (docs/results/v2/grid), without the heading progress, is remade by
# the train_sb3.py command in its README.
ComPush-v2: &compush-v2-ppo
  <<: *compush-ppo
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
  <<: *compush-v2-ppo
ComPushUnseen-v2:
  <<: *compush-v2-ppo
ComPushLabUnseen-v2:
  <<: *compush-v2-ppo
