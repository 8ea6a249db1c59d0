# The hidden-task suite (issue 18), its point rows: a hidden goal (PointGoal), hidden dynamics redrawn per
# episode (PointDynamics), and dynamics that change within an episode (every=25, half an episode).
# Variants: the oracle (task revealed), SAC, SAC on the last 3 raw transitions, recurrent SAC, LC-SAC.
# The other rows stand in files of their own (steps and seeds differ): reach_fixed, cheetah_vel,
# cheetah_dynamics, mujoco_plain.
name: suite_point
steps: 50000
eval_every: 2000
seeds: 5
base: {eval_episodes: 20, checkpoint_every: 10000}
envs:
  - lcsac/PointGoal-v0
  - lcsac/PointDynamics-v0
  - lcsac/PointDynamics-v0?every=25
variants:
  oracle: {algo: sac, env_options: reveal=true}
  SAC: {algo: sac}
  LC-SAC: {algo: lcsac}
  rsac: {algo: rsac}
  SAC-history-3: {algo: sac, history_length: 3}
