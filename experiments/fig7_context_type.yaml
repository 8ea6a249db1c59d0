# Paper Fig. 7: deterministic vs probabilistic context x positive (s, a, r) vs s alone, on push-1.
# The paper's LC-SAC (preset: paper); infonce-s predicts the next s alone. Drop the preset for the lcsac defaults.
name: fig7_context_type
steps: 1000000
eval_every: 10000
seeds: 5
base: {preset: paper}
envs: [metaworld/push-v3-1]
variants:
  deterministic-sar: {context_type: deterministic, encoder_objective: infonce}
  deterministic-s: {context_type: deterministic, encoder_objective: infonce-s}
  probabilistic-sar: {context_type: probabilistic, encoder_objective: infonce, beta_kl: 0.2}
  probabilistic-s: {context_type: probabilistic, encoder_objective: infonce-s, beta_kl: 0.2}
