# Issue 18: the LayerNorm critic on cheetah-vel (the suite's protocol, suite/cheetah_vel.yaml). After every
# hidden layer (LC-SAC's default) LC-SAC never learns to run (seed 0: -396 at 300k); without it it does
# (-82 at 250k; SAC -199, oracle -68). LayerNorm after one hidden layer only (screens/critic_norm_reach.yaml
# on reach first); seed 0, read at each evaluation against the suite's runs.
name: critic_norm_vel
steps: 300000
eval_every: 10000
seeds: 1
# beta_presquash: 0.0, bootstrap_context: next: the hinge off and c' in every TD target, as these runs were
# made before each became LC-SAC's default (screens 14, 15)
base: {beta_presquash: 0.0, bootstrap_context: next, algo: lcsac, eval_episodes: 20, checkpoint_every: 25000, max_episode_steps: 200}
envs: [metarl/cheetah-vel-v5]
variants:
  ln-first: {critic_layer_norm: first, seeds: 2}  # seed 1: does it learn to run on another seed?
  ln-last: {critic_layer_norm: last}
  # its entropy climbs (2.1 to 3.1) under a fixed alpha = 0.2 while the Q of an action differs from a random
  # one's by 0.9, against a spread of 86 over targets: a tuned alpha (SAC's target entropy -|A|) keeps it down
  ln-autotune: {critic_layer_norm: "true", autotune_alpha: true, seeds: 2}
