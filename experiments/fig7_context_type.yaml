# Paper Fig. 7: deterministic vs probabilistic context x positive (s, a, r) vs s alone, on push-1.
# The paper's LC-SAC (preset: paper, SPEC §1); drop the preset to run the lcsac defaults.
name: fig7_context_type
steps: 1000000
eval_every: 10000
seeds: 5
base: {preset: paper}
envs: [metaworld/push-v3-1]
variants:
  deterministic-sar: {context_type: deterministic, positive: sar}
  deterministic-s: {context_type: deterministic, positive: s}
  probabilistic-sar: {context_type: probabilistic, positive: sar, beta_kl: 0.2}
  probabilistic-s: {context_type: probabilistic, positive: s, beta_kl: 0.2}
