# The hidden-task suite, its hidden-goal row (PointGoal): the README's Results row, with today's defaults (LC-SAC) against SAC, the
# oracle (SAC shown the hidden task), SAC on the last three raw transitions and recurrent SAC.
# Also the paper's LC-SAC (preset: paper) on 3 seeds.
name: pointgoal
steps: 50000
eval_every: 2000
seeds: 5
base: {eval_episodes: 20, checkpoint_every: 10000}
envs: [lcsac/PointGoal-v0]
roles: {sac: SAC, oracle: oracle, peer: rsac}
variants:
  oracle: {algo: sac, env_options: reveal=true}
  SAC: {algo: sac}
  LC-SAC: {algo: lcsac}
  SAC-history-3: {algo: sac, history_length: 3}
  rsac: {algo: rsac}
  LC-SAC-paper: {algo: lcsac, preset: paper, seeds: 3}
