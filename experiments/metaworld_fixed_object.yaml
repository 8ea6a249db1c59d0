# Meta-World ML1 with the goal really hidden: every task starts its object at the same place
# (object=fixed), so only the goal tells the 10 tasks apart and nothing in the observation gives it.
# In metaworld_hidden_goal.yaml each task's visible object start names the task (see docs/results/metaworld).
# LC-SAC (defaults) against SAC and the oracle that sees the goal; 3 seeds, 100,000 steps.
name: metaworld_fixed_object
steps: 100000
eval_every: 10000
seeds: 3
base: {eval_episodes: 10, checkpoint_every: 10000}
envs: ["metaworld/reach-v3-10?object=fixed"]
variants:
  oracle: {algo: sac, env_options: reveal=true}
  SAC: {algo: sac}
  LC-SAC: {algo: lcsac}
