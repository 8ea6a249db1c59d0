name: suite_point
steps: 50000
eval_every: 2000
seeds:
- 0
base:
  eval_episodes: 20
  checkpoint_every: 10000
envs:
- lcsac/PointDynamics-v0
variants:
  oracle:
    algo: sac
    env_options: reveal=true
  SAC:
    algo: sac
  LC-SAC:
    algo: lcsac
  rsac:
    algo: rsac
scale: 1.0
