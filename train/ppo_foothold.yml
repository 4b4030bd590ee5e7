# rl-zoo3 hyperparameters for frog-env (the defaults of train/ppo.py for this id). Run from
# the repo root, with the `zoo` extra installed (pip install -c constraints.txt -e ".[zoo]"):
#
#   python -m rl_zoo3.train --algo ppo --env frog_env/FrogCrossFoothold-v0 \
#       --gym-packages frog_env --conf-file train/ppo_foothold.yml
#
# (add -n 500 for a smoke run). Evaluate the run (docs/training.md):
#   python -m baselines.model_io convert logs/ppo/frog_env-FrogCrossFoothold-v0_1 --trust-pickle
#   python -m baselines.evaluate --policy logs/ppo/frog_env-FrogCrossFoothold-v0_1 --suite dense
# One env step is one gait period (~25-60 ms of CPU).
# rl-zoo3 makes the env with gym.make(id, **env_kwargs): layouts come from the env's own
# generator (TerrainConfig defaults) seeded with plain ints, which cannot reproduce any
# suite's layouts (baselines/suites.py), so the leaderboard's test split stays held out.
# env_kwargs mirror train/ppo.py (FOOTHOLD_ENV_KWARGS): violations are counted and penalised
# rather than ending the episode (as in every evaluation suite); against the ~+400 forward
# reward of an 8 m crossing a violation costs 100 and a fall 300.
frog_env/FrogCrossFoothold-v0:
  n_envs: 2
  n_timesteps: !!float 8192
  policy: "MlpPolicy"
  normalize: true
  n_steps: 128
  batch_size: 64
  n_epochs: 10
  learning_rate: !!float 1e-4
  target_kl: 0.02
  gamma: 0.98
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  policy_kwargs: "dict(log_std_init=-3.0, net_arch=[64, 64])"
  env_kwargs:
    terminate_on_violation: false
    fall_penalty: 300.0
    violation_penalty: 100.0
