# Issue 18, part 2: the levers that might make the defaults hold beyond PointGoal, screened in the loop on
# two point tasks (a hidden goal, hidden dynamics) before the slow rows (reach with the object fixed, offline
# first with scripts/encoder_screen.py, then 50k in the loop). 50k steps, 2 seeds, the pointgoal protocol.
# PointGoal must not regress (5-seed mean >= -11 for any new default).
name: suite_levers
steps: 50000
eval_every: 2000
seeds: 2
base: {algo: lcsac, eval_episodes: 20, checkpoint_every: 10000}
envs: [lcsac/PointGoal-v0, lcsac/PointDynamics-v0]
variants:
  defaults: {}
  input-norm: {encoder_input_norm: true}
  input-norm-no-squash: {encoder_input_norm: true, context_squash: none}
  critic-layer-norm: {critic_layer_norm: true}
  autotune-alpha: {autotune_alpha: true}
  beta-critic-0.1: {beta_critic: 0.1}
  encoder-ema: {encoder_ema: 0.002}      # a 500-update burst moves the average 63 % of the way
