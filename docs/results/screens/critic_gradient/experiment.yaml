# Issue 18, section 2's last levers: the critic's gradient into the encoder (beta_critic, the paper's beta_1;
# Fig. 10 studies 0, 0.5, 1) with today's defaults, on the three point rows, 2 seeds, against today's
# defaults' seeds 0-1 there (bootstrap-start in screens/bootstrap_points.yaml: the same configuration, not
# run again). beta_critic=1 ran on cheetah-vel in screen 15 (critic_gradient_vel.yaml: the critic's TD error
# spiked to 40 at 55k and it stood still to 100k), and in screen 1 it was worse on PointGoal (-48.0 against
# -29.9) under the defaults of the time, so the milder 0.5 runs here. Separate contexts for the actor and the
# critic (one encoder each, only the critic's trained by the critic's loss) are worth building only if this
# helps the critic and hurts the actor.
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
scale: 1.0
