name: reach_levers
steps: 50000
eval_every: 10000
seeds: 1
base: {algo: lcsac, eval_episodes: 20, checkpoint_every: 10000}
envs: ["metaworld/reach-v3-10?object=fixed"]
variants:
  encoder-ema: {encoder_ema: 0.002}
  critic-layer-norm: {critic_layer_norm: true}
  std-lr1e-3: {state_targets: standardized, encoder_lr: 0.001}
  std-no-squash: {state_targets: standardized, context_squash: none}
scale: 1.0
