# Paper Fig. 11: context dimension d in {5, 10} x window l in {20, 100} on pick-place.
# The paper's LC-SAC (preset: paper); drop the preset to run the lcsac defaults.
name: fig11_dim_window
steps: 1000000
eval_every: 10000
seeds: 5
base: {preset: paper}
envs: [metaworld/pick-place-v3-10]
variants:
  d5-l20: {context_dim: 5, window: 20}
  d5-l100: {context_dim: 5, window: 100}
  d10-l20: {context_dim: 10, window: 20}
  d10-l100: {context_dim: 10, window: 100}
