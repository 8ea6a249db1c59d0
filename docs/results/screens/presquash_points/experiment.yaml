name: presquash_points
steps: 50000
eval_every: 2000
seeds: 2
base:
  bootstrap_context: next
  algo: lcsac
  eval_episodes: 20
  checkpoint_every: 10000
envs:
- lcsac/PointGoal-v0
- lcsac/PointDynamics-v0
- lcsac/PointDynamics-v0?every=25
variants:
  presquash-1:
    beta_presquash: 1.0
scale: 1.0
