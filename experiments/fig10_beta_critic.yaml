# Paper Fig. 10: weight of the critic loss in the encoder objective, beta_1 in {0, 0.5, 1}.
# The paper's LC-SAC (preset: paper); drop the preset to run the lcsac defaults.
name: fig10_beta_critic
steps: 1000000
eval_every: 10000
seeds: 5
base: {preset: paper}
envs: [metaworld/push-v3-10]
variants:
  beta_critic-0: {beta_critic: 0.0}
  beta_critic-0.5: {beta_critic: 0.5}
  beta_critic-1: {beta_critic: 1.0}
