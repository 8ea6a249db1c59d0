name: context_levers
steps: 20000
eval_every: 2000
seeds: 2
base:
  algo: lcsac
  eval_episodes: 20
  encoder_hidden: 64
  context_update_every: 1000
  context_updates_per_step: 0.25
envs:
- lcsac/PointGoal-v0
variants:
  reward-refresh:
    encoder_objective: reward
    horizon: 10
    refresh_contexts: true
  reward-stored:
    encoder_objective: reward
    horizon: 10
  reward-refresh-critic:
    encoder_objective: reward
    horizon: 10
    refresh_contexts: true
    beta_critic: 1.0
  infonce-refresh:
    refresh_contexts: true
  infonce-stored: {}
scale: 1.0
