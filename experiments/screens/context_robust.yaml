# Screen 5 of the context issue: what keeps the encoder alive on Meta-World (screen 4: a tanh-squashed
# context dies there at encoder lr 3e-3) without losing PointGoal. The defaults against no squash, one of
# the two levers that kept it alive offline (the other, encoder lr 1e-3, cost 4.5 points here in screen 3),
# on PointGoal first (20k steps, 2 seeds, the screens' protocol).
name: context_robust
steps: 20000
eval_every: 2000
seeds: 2
base: {algo: lcsac, eval_episodes: 20}
envs: [lcsac/PointGoal-v0]
variants:
  defaults: {}
  no-squash: {context_squash: none}
