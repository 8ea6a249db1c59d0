# Screen 1 of the context issue: which levers make the context carry PointGoal's hidden goal?
# Every variant: encoder updates in small bursts (250 every 1000 steps), LSTM 64; 2 seeds, 20k steps.
name: context_levers
steps: 20000
eval_every: 2000
seeds: 2
base: {algo: lcsac, eval_episodes: 20, encoder_hidden: 64, context_update_every: 1000,
       context_updates_per_step: 0.25, encoder_lr: 0.0003, context_warmup_updates: 0, refresh_contexts: false,
       encoder_objective: infonce}
envs: [lcsac/PointGoal-v0]
variants:
  reward-refresh: {encoder_objective: reward, decode_horizon: 10, refresh_contexts: true}
  reward-stored: {encoder_objective: reward, decode_horizon: 10}
  reward-refresh-critic: {encoder_objective: reward, decode_horizon: 10, refresh_contexts: true,
                          beta_critic: 1.0}
  infonce-refresh: {refresh_contexts: true}
  infonce-stored: {}
