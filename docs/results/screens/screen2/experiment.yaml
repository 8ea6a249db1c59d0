name: context_schedule
steps: 20000
eval_every: 2000
seeds: 2
base:
  algo: lcsac
  eval_episodes: 20
  encoder_objective: reward
  horizon: 30
  encoder_hidden: 64
  encoder_lr: 0.003
  refresh_contexts: true
  context_warmup_updates: 2000
envs:
- lcsac/PointGoal-v0
variants:
  warm-freeze:
    context_update_every: 1000000000
  warm-100-every-1000:
    context_update_every: 1000
    context_updates_per_step: 0.1
  warm-500-every-5000:
    context_update_every: 5000
    context_updates_per_step: 0.1
  infonce-warm-freeze:
    encoder_objective: infonce
    horizon: 1
    context_update_every: 1000000000
  no-warm-250-every-1000:
    context_warmup_updates: 0
    context_update_every: 1000
    context_updates_per_step: 0.25
scale: 1.0
