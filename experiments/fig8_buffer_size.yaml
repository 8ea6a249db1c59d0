# Paper Fig. 8: replay buffer size rlbs 1e6 vs 1e5 on reach-10.
name: fig8_buffer_size
steps: 1000000
eval_every: 10000
seeds: 5
envs: [metaworld/reach-v3-10]
variants:
  rlbs-1e6: {buffer_size: 1000000}
  rlbs-1e5: {buffer_size: 100000}
