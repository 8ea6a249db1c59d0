# Issue 18: the state decoder (beta_state) in the loop, after the offline screen on PointDynamics every=25
# (scripts/encoder_screen.py on LC-SAC seed 0's data, 2000 updates, 2 encoder seeds: probe_r2 0.02 with the
# defaults, 0.36 with beta_state=1, 0.50 with beta_state=1 and decode_horizon=5). On the three point rows of
# the suite, 50k steps, 2 seeds, the suite's protocol; the defaults' own runs are seeds 0-1 of LC-SAC in
# suite/point.yaml and in the pointgoal study (the same configuration), so they are not run again here.
name: state_decoding
steps: 50000
eval_every: 2000
seeds: 2
# the defaults these runs were made with, before the state floor, standardized targets, the LayerNorm
# critic and the hinge became defaults (screens 8, 9, 14)
# bootstrap_context: next: c' in every TD target, as these runs were made before start became the default (screen 15)
base: {bootstrap_context: next, algo: lcsac, eval_episodes: 20, checkpoint_every: 10000, state_var_floor: 0.0, state_targets: raw,
       critic_layer_norm: "false", beta_presquash: 0.0}
envs:
  - lcsac/PointDynamics-v0?every=25
  - lcsac/PointDynamics-v0
  - lcsac/PointGoal-v0
variants:
  state-decoding: {beta_state: 1.0}
  state-decoding-horizon-5: {beta_state: 1.0, decode_horizon: 5}
