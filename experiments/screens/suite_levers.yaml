# Issue 18, part 2: the levers that might make the defaults hold beyond PointGoal, screened in the loop on
# the hidden goal (PointGoal, the regression check: a new default must keep its 5-seed mean >= -11) and on
# the point task where the defaults fall short (PointDynamics with the dynamics redrawn every 25 steps:
# LC-SAC closed 50 % of the SAC-to-oracle gap on seed 0, the target is 60 %), before the slow rows (reach
# with the object fixed, offline first with scripts/encoder_screen.py, then 50k in the loop).
# 50k steps, 2 seeds, the pointgoal protocol. The defaults' own runs are seeds 0-1 of LC-SAC in the
# pointgoal study and in suite/point.yaml (the same configuration), so they are not run again here.
name: suite_levers
steps: 50000
eval_every: 2000
seeds: 2
base: {algo: lcsac, eval_episodes: 20, checkpoint_every: 10000}
envs:
  - lcsac/PointDynamics-v0?every=25
  - lcsac/PointGoal-v0
variants:
  window-10: {window: 10}                # half the window: old dynamics leave it 10 steps after a redraw
  decode-horizon-5: {decode_horizon: 5}  # decode 5 steps past the window, not 30 (a redraw every 25 steps)
  window-10-decode-horizon-5: {window: 10, decode_horizon: 5}
  input-norm: {encoder_input_norm: true}
  input-norm-no-squash: {encoder_input_norm: true, context_squash: none}
  critic-layer-norm: {critic_layer_norm: true}
  autotune-alpha: {autotune_alpha: true}
  beta-critic-0.1: {beta_critic: 0.1}
  encoder-ema: {encoder_ema: 0.002}      # a 500-update burst moves the average 63 % of the way
