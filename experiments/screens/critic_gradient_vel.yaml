# Issue 18: cheetah-vel is the row where LC-SAC misses the gap target (47 %) and rsac, whose encoder is trained
# end to end by the critic, leads (2.2 sd at 220k). LC-SAC's context carries the target (probe 0.99) and is
# used (swap loss 109-159), yet LC-SAC learns to run later than SAC (near standing still at 100k on every
# seed, SAC 175-222 below zero there). The lever between the two designs: the critic's gradient into the
# encoder (beta_critic, the paper's beta_1, Fig. 10), with today's defaults (the hinge on), seeds 0-1, read
# against the suite's LC-SAC-presquash-1 seeds 0-1 (suite/cheetah_vel.yaml: today's defaults) at each evaluation.
name: critic_gradient_vel
steps: 300000
eval_every: 10000
seeds: 2
base: {algo: lcsac, eval_episodes: 20, checkpoint_every: 25000, max_episode_steps: 200}
envs: [metarl/cheetah-vel-v5]
variants:
  beta-critic-1: {beta_critic: 1.0}
