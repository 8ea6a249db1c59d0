# Issue 18, section 2's last levers: the critic's gradient into the encoder (beta_critic, the paper's beta_1;
# Fig. 10 studies 0, 0.5, 1) with today's defaults, on the three point rows, 2 seeds, against the defaults'
# seeds 0-1 there (screens/presquash_points.yaml since screen 14: the same configuration, not run again; on
# cheetah-vel, screen 15, beta_critic=1 made the critic's TD error spike, to 40 at 55k). Screen 1 found
# beta_critic=1 worse (-48.0 against -29.9, a collapse at 20k) under the defaults of the time (InfoNCE-era
# encoder, no state decoder, no LayerNorm critic). Separate contexts for the actor and the critic (one
# encoder each, only the critic's trained by the critic's loss) are worth building only if this helps the
# critic and hurts the actor. Not yet run.
name: critic_gradient
steps: 50000
eval_every: 2000
seeds: 2
base: {algo: lcsac, eval_episodes: 20, checkpoint_every: 10000}
envs:
  - lcsac/PointDynamics-v0
  - lcsac/PointDynamics-v0?every=25
  - lcsac/PointGoal-v0
variants:
  beta-critic-0.5: {beta_critic: 0.5}
  beta-critic-1: {beta_critic: 1.0}
