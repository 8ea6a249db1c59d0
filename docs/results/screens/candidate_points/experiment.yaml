# Issue 18: the reach screen's best (experiments/screens/reach_levers.yaml, std-lr1e-3-ln: state decoder on
# z-scores, encoder lr 1e-3, LayerNorm critic; success 0.65 at 50k on reach seed 0 against SAC's 0.45) on the
# point rows, before any of it becomes a default: a default must hold there too (PointGoal's 5-seed mean >= -11).
# Seed 0 first, the suite's protocol; the references are LC-SAC's seed 0 in the pointgoal study and the suite.
name: candidate_points
steps: 50000
eval_every: 2000
seeds: 1
# beta_presquash: 0.0, bootstrap_context: next: the hinge off and c' in every TD target, as these runs were
# made before each became LC-SAC's default (screens 14, 15)
base: {beta_presquash: 0.0, bootstrap_context: next, algo: lcsac, eval_episodes: 20, checkpoint_every: 10000}
envs:
  - lcsac/PointGoal-v0
  - lcsac/PointDynamics-v0
  - lcsac/PointDynamics-v0?every=25
variants:
  std-lr1e-3-ln: {state_targets: standardized, encoder_lr: 0.001, critic_layer_norm: true}
  # the same at the default encoder lr: today's defaults (PointGoal 5 seeds; the PointDynamics rows seeds 0-2
  # so far), published as the suite's LC-SAC too
  std-ln: {state_targets: standardized, critic_layer_norm: true, seeds: 5}
scale: 1.0
