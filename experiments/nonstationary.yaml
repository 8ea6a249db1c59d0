# Beyond the paper: physics that change per episode and within an episode.
name: nonstationary
steps: 1000000
eval_every: 10000
seeds: 5
envs:
  - nonstationary/HalfCheetah-v5?params=mass,damping,friction&scale=0.5:2&every=episode
  - nonstationary/HalfCheetah-v5?params=mass,damping,friction&scale=0.5:2&every=200
  - metarl/cheetah-vel-v5
  - metarl/cheetah-dir-v5
variants:
  LC-SAC: {algo: lcsac}
  SAC: {algo: sac}
