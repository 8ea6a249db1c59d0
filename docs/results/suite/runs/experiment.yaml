name: suite_point
steps: 50000
eval_every: 2000
seeds: 5
base:
  eval_episodes: 20
  checkpoint_every: 10000
envs:
- lcsac/PointDynamics-v0
- lcsac/PointDynamics-v0?every=25
variants:
  oracle:
    algo: sac
    env_options: reveal=true
  SAC:
    algo: sac
  LC-SAC:
    algo: lcsac
  LC-SAC-before:
    algo: lcsac
    beta_state: 0.0
    seeds: 2
  SAC-history-3:
    algo: sac
    history_length: 3
    seeds: 3
  rsac:
    algo: rsac
    seeds: 3
scale: 1.0
