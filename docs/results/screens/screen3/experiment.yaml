name: context_refine
steps: 20000
eval_every: 2000
seeds: 2
base:
  algo: lcsac
  eval_episodes: 20
  encoder_objective: reward
  decode_horizon: 30
  encoder_hidden: 64
  encoder_lr: 0.003
  refresh_contexts: true
  context_warmup_updates: 2000
  context_update_every: 1000
  context_updates_per_step: 0.1
envs:
- lcsac/PointGoal-v0
variants:
  infonce:
    encoder_objective: infonce
  stored-contexts:
    refresh_contexts: false
  horizon-10:
    decode_horizon: 10
  encoder-lr-1e-3:
    encoder_lr: 0.001
scale: 1.0
