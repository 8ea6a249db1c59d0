# Issue 18: cheetah-vel is the row where LC-SAC misses the gap target (47 %) and rsac, whose encoder is trained
# end to end by the critic, leads (2.2 sd at 220k). LC-SAC's context carries the target (probe 0.99) and is
# used (swap loss 109-159), yet LC-SAC learns to run later than SAC (near standing still at 100k on every
# seed, SAC 175-222 below zero there), with a critic whose TD error (train.csv's loss_q) is 10-17x SAC's and
# the oracle's from 15k steps on (893 at an episode's first step, where the window is empty and c' already
# names the target: the task's whole spread of values lands in one target; scripts/td_errors.py) and a
# policy entropy of 1.5-1.9 against their 2.5-3.1. Two levers against the noise in the critic's targets, with
# today's defaults (the hinge on), seed 1, read against the suite's LC-SAC-presquash-1 seed 1
# (suite/cheetah_vel.yaml: today's defaults) at each evaluation:
# - the critic's gradient into the encoder (beta_critic, the paper's beta_1, Fig. 10): rsac's encoder is
#   trained that way, and its TD error falls from 20 to 5 between 30k and 200k while LC-SAC's stays at 10-17;
# - one context for both ends of the backup (bootstrap_context=current, PEARL's one z): the target of an
#   episode's first step is then V(s_1, c_0), the value under the same ignorance, not under the named task.
name: critic_gradient_vel
steps: 300000
eval_every: 10000
seeds: [0, 1]
base: {algo: lcsac, eval_episodes: 20, checkpoint_every: 25000, max_episode_steps: 200}
envs: [metarl/cheetah-vel-v5]
variants:
  beta-critic-1: {beta_critic: 1.0, bootstrap_context: next, seeds: [1]}
  bootstrap-current: {bootstrap_context: current}
  # c at an episode's first step only (where the window is empty), c' elsewhere
  bootstrap-start: {bootstrap_context: start, seeds: [0, 1, 2]}
scale: 1.0
