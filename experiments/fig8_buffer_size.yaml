# Paper Fig. 8: replay buffer size rlbs 1e6 vs 1e5 on reach-10.
# The paper's LC-SAC (preset: paper); drop the preset to run the lcsac defaults.
name: fig8_buffer_size
steps: 1000000
eval_every: 10000
seeds: 5
base: {preset: paper}
envs: [metaworld/reach-v3-10]
variants:
  rlbs-1e6: {buffer_size: 1000000}
  rlbs-1e5: {buffer_size: 100000}
