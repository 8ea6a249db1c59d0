name: pointgoal
steps: 50000
eval_every: 2000
seeds: 3
base:
  eval_episodes: 20
envs:
- lcsac/PointGoal-v0
variants:
  LC-SAC:
    algo: lcsac
  LC-SAC-frozen-encoder:
    algo: lcsac
    freeze_encoder: true
  SAC:
    algo: sac
scale: 0.2
