# Screen 15's candidate on the suite's changing-physics row (suite/cheetah_dynamics.yaml: HalfCheetah whose six
# motors are each weakened by a hidden factor drawn every episode): c in the TD target at an episode's first
# step only (bootstrap_context=start). Read against that file's LC-SAC-presquash-1 seed 0 (today's defaults:
# 80 % of the gap on seeds 0-1) at each evaluation; 10 evaluation episodes every 10k as there.
name: bootstrap_gear
steps: 200000
eval_every: 10000
seeds: [0, 1, 2]
base: {algo: lcsac, eval_episodes: 10, checkpoint_every: 20000}
envs: ["nonstationary/HalfCheetah-v5?params=gear&scale=0.1:1"]
variants:
  bootstrap-start: {bootstrap_context: start}
scale: 1.0
