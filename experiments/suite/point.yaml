# The hidden-task suite (issue 18), its point rows: hidden dynamics redrawn per episode (PointDynamics),
# and dynamics that change within an episode (every=25, half an episode). The hidden-goal row, PointGoal, is
# the pointgoal study (experiments/pointgoal.yaml: the same protocol, 5 seeds of every variant).
# Variants: the oracle (task revealed), SAC, LC-SAC, SAC on the last 3 raw transitions, recurrent SAC, and
# LC-SAC as it was before the state decoder became a default (beta_state=0), on 2 seeds.
# rsac (3x LC-SAC's time a step) runs 3 seeds, as the issue allows when time is short; SAC + history 5.
# The other rows stand in files of their own (steps and seeds differ): reach_fixed, cheetah_vel,
# cheetah_dynamics, mujoco_plain.
name: suite_point
steps: 50000
eval_every: 2000
seeds: 5
# beta_presquash: 0.0, bootstrap_context: next: the hinge off and c' in every TD target, as these runs were
# made before each became LC-SAC's default (screens 14, 15)
base: {beta_presquash: 0.0, bootstrap_context: next, eval_episodes: 20, checkpoint_every: 10000}
envs:
  - lcsac/PointDynamics-v0
  - lcsac/PointDynamics-v0?every=25
variants:
  oracle: {algo: sac, env_options: reveal=true}
  SAC: {algo: sac}
  LC-SAC: {algo: lcsac}
  # the defaults until screen 9: LayerNorm after every hidden layer of the critics, not the first only
  LC-SAC-ln-all: {algo: lcsac, critic_layer_norm: "true"}
  # the defaults before standardized state targets and the LayerNorm critic (reach's screen 8)
  LC-SAC-raw-no-ln: {algo: lcsac, state_targets: raw, state_var_floor: 0.0, critic_layer_norm: "false"}
  LC-SAC-before: {algo: lcsac, beta_state: 0.0, critic_layer_norm: "false", seeds: 2}
  SAC-history-3: {algo: sac, history_length: 3}
  rsac: {algo: rsac, context_squash: tanh, seeds: 3}   # as the published runs ran (auto is none for rsac now)
  # SAC with a LayerNorm critic after every layer (LC-SAC's until screen 9; auto is off for SAC): the fair SAC reference
  SAC-ln: {algo: sac, critic_layer_norm: "true", seeds: 2}
