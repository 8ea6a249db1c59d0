# The built-in hidden-goal task, against the oracle (the goal revealed) and the simplest baseline that could
# win (SAC on the last 3 raw transitions). The paper's preset is the slow one and runs last.
name: pointgoal
steps: 50000
eval_every: 2000
seeds: 5
base: {eval_episodes: 20, checkpoint_every: 10000}
envs: [lcsac/PointGoal-v0]
variants:
  oracle: {algo: sac, env_options: reveal=true}
  SAC: {algo: sac}
  SAC-history-3: {algo: sac, history_length: 3}
  LC-SAC: {algo: lcsac}
  LC-SAC-paper-frozen-encoder: {algo: lcsac, preset: paper, freeze_encoder: true}
  LC-SAC-paper: {algo: lcsac, preset: paper}
