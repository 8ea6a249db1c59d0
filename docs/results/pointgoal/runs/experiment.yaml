name: pointgoal
steps: 50000
eval_every: 2000
seeds: 5
base:
  eval_episodes: 20
  checkpoint_every: 10000
envs:
- lcsac/PointGoal-v0
variants:
  LC-SAC:
    algo: lcsac
  LC-SAC-before:
    algo: lcsac
    beta_state: 0.0
  SAC-history-3:
    algo: sac
    history_length: 3
  SAC:
    algo: sac
  rsac:
    algo: rsac
  oracle:
    algo: sac
    env_options: reveal=true
  LC-SAC-paper-frozen-encoder:
    algo: lcsac
    preset: paper
    freeze_encoder: true
  LC-SAC-paper:
    algo: lcsac
    preset: paper
    seeds: 3
scale: 1.0
