# The hidden-task suite, its hidden-dynamics rows (PointDynamics redrawn per episode, and every 25 steps): the README's Results row, with today's defaults (LC-SAC) against SAC, the
# oracle (SAC shown the hidden task), SAC on the last three raw transitions and recurrent SAC.
name: suite_point
steps: 50000
eval_every: 2000
seeds: 5
base: {eval_episodes: 20, checkpoint_every: 10000}
envs:
  - lcsac/PointDynamics-v0
  - lcsac/PointDynamics-v0?every=25
roles: {sac: SAC, oracle: oracle, peer: rsac}
variants:
  oracle: {algo: sac, env_options: reveal=true}
  SAC: {algo: sac}
  LC-SAC: {algo: lcsac}
  SAC-history-3: {algo: sac, history_length: 3}
  rsac: {algo: rsac}
