# Meta-World ML1 with the goal hidden: LC-SAC (defaults) against SAC and the oracle that sees the goal.
# 3 seeds, 100,000 steps (scale 1); reach first, then push.
name: metaworld_hidden_goal
steps: 100000
eval_every: 10000
seeds: 3
base: {eval_episodes: 10, checkpoint_every: 10000}
envs: [metaworld/reach-v3-10, metaworld/push-v3-10]
variants:
  oracle: {algo: sac, env_options: reveal=true}
  SAC: {algo: sac}
  LC-SAC: {algo: lcsac}
