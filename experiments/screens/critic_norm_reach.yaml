# Issue 18: a LayerNorm critic that holds on reach AND cheetah-vel. After every hidden layer (today's
# default for LC-SAC, critic_layer_norm=auto) it made LC-SAC work on reach with the object fixed (50k, seeds
# 0-1: success 0.75, 0.55; without it 0.00-0.30), and it keeps LC-SAC from learning to run on cheetah-vel
# (seed 0: -396 at 300k; without it -82 at 250k). LayerNorm after one hidden layer only, on reach first
# (50k, 2 seeds, the suite's protocol); today's defaults and SAC come from screens/reach_levers (std-ln, SAC-ln)
# and the suite.
name: critic_norm_reach
steps: 50000
eval_every: 10000
seeds: 2
# beta_presquash: 0.0, bootstrap_context: next: the hinge off and c' in every TD target, as these runs were
# made before each became LC-SAC's default (screens 14, 15)
base: {beta_presquash: 0.0, bootstrap_context: next, algo: lcsac, eval_episodes: 20, checkpoint_every: 10000}
envs: ["metaworld/reach-v3-10?object=fixed"]
variants:
  ln-first: {critic_layer_norm: first}  # bounds the input layer's features only: how steep Q can be in c
  ln-last: {critic_layer_norm: last}    # bounds the features Q is read from (Ball et al.: |Q| <= |w|)
  ln-autotune: {critic_layer_norm: "true", autotune_alpha: true}  # every layer (today's default) with a tuned alpha: critic_norm_vel's lever
