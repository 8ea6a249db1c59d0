# The hidden-task suite (issue 18): HalfCheetah whose body masses and joint damping are scaled by hidden
# factors drawn log-uniformly from 0.3 to 3 every episode. Chosen by experiments/suite/cheetah_dynamics_search.yaml
# (1 seed, 100k steps: oracle 602, SAC 427, the oracle 41 % ahead; the issue asks for at least 15 %).
name: suite_cheetah_dynamics
steps: 200000
eval_every: 10000
seeds: 3
# beta_presquash: 0.0, bootstrap_context: next: the hinge off and c' in every TD target, as these runs were
# made before each became LC-SAC's default (screens 14, 15)
base: {beta_presquash: 0.0, bootstrap_context: next, eval_episodes: 20, checkpoint_every: 25000}
envs: ["nonstationary/HalfCheetah-v5?params=mass,damping&scale=0.3:3"]
variants:
  oracle: {algo: sac, env_options: reveal=true}
  SAC: {algo: sac}
  LC-SAC: {algo: lcsac}
  # the defaults until screen 9: LayerNorm after every hidden layer of the critics (seeds 0-1)
  LC-SAC-ln-all: {algo: lcsac, critic_layer_norm: "true", seeds: 2}
  rsac: {algo: rsac}
  SAC-history-3: {algo: sac, history_length: 3}
  # SAC with a LayerNorm critic after every layer (LC-SAC's until screen 9; auto is off for SAC): separates what the
  # critic's LayerNorm does on HalfCheetah from what the context does (seed 0)
  SAC-ln: {algo: sac, critic_layer_norm: "true", seeds: 1}
  # the oracle with the same critic: SAC-ln ends above the plain oracle here, so the gap needs this one
  oracle-ln: {algo: sac, env_options: reveal=true, critic_layer_norm: "true", seeds: 1}
scale: 1.0
