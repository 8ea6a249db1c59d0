# Paper Fig. 6: Meta-World ML1 with hidden goals, LC-SAC vs SAC.
# The paper's LC-SAC (preset: paper); drop the preset to run the lcsac defaults.
name: fig6_metaworld
steps: 1000000
eval_every: 10000
seeds: 5
base: {preset: paper}
envs: [metaworld/push-v3-1, metaworld/push-v3-10, metaworld/reach-v3-10, metaworld/pick-place-v3-10]
variants:
  LC-SAC: {algo: lcsac}
  SAC: {algo: sac}
