name: state_decoding
steps: 50000
eval_every: 2000
seeds: 2
base:
  bootstrap_context: next
  algo: lcsac
  eval_episodes: 20
  checkpoint_every: 10000
  state_var_floor: 0.0
  state_targets: raw
  critic_layer_norm: 'false'
  beta_presquash: 0.0
envs:
- lcsac/PointDynamics-v0?every=25
- lcsac/PointDynamics-v0
- lcsac/PointGoal-v0
variants:
  state-decoding:
    beta_state: 1.0
  state-decoding-horizon-5:
    beta_state: 1.0
    decode_horizon: 5
scale: 1.0
