# Screen 15's candidate on Meta-World reach with the object fixed (the suite's protocol, suite/reach_fixed.yaml:
# 150k steps): c in the TD target at an episode's first step only (bootstrap_context=start), which kept
# cheetah-vel's early running and held the point rows on 5 seeds of 6. Screen 8 found c at every step
# (current) at success 0 at 50k under the defaults of the time. Today's defaults' seed 0 is the suite's
# LC-SAC-presquash-1 seed 0 (0.75 at 150k). Seed 0: 1.00 at 150k (40 final episodes 1.00, held-out goals
# 0.75; seed 1: 0.75, 0.675, 0.725; docs/results/screens/bootstrap_reach/).
name: bootstrap_reach
steps: 150000
eval_every: 10000
seeds: [0, 1, 2]
base: {algo: lcsac, eval_episodes: 20, checkpoint_every: 25000}
envs: ["metaworld/reach-v3-10?object=fixed"]
variants:
  bootstrap-start: {bootstrap_context: start}
scale: 1.0
