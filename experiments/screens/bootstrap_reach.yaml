# Screen 15 on Meta-World reach with the object fixed (the suite's protocol, suite/reach_fixed.yaml: 150k
# steps): one context for both ends of the backup (bootstrap_context=current). Screen 8 found it at success 0
# at 50k under the defaults of the time (no LayerNorm critic, encoder lr 1e-3, raw state targets); today's
# defaults' seed 0 is the suite's LC-SAC-presquash-1 seed 0 (0.75 at 150k).
name: bootstrap_reach
steps: 150000
eval_every: 10000
seeds: [0]
base: {algo: lcsac, eval_episodes: 20, checkpoint_every: 25000}
envs: ["metaworld/reach-v3-10?object=fixed"]
variants:
  bootstrap-current: {bootstrap_context: current}
