# Paper Fig. 9: encoder update interval N_c = 5000 / 500 / 50 on push.
# The paper's LC-SAC (preset: paper); drop the preset to run the lcsac defaults.
name: fig9_context_update_every
steps: 1000000
eval_every: 10000
seeds: 5
base: {preset: paper}
envs: [metaworld/push-v3-10]
variants:
  N_c-5000: {context_update_every: 5000}
  N_c-500: {context_update_every: 500}
  N_c-50: {context_update_every: 50}
