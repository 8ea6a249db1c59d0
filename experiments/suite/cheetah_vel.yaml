# The hidden-task suite (issue 18): cheetah-vel with PEARL's 200-step episodes, a hidden target velocity.
# PEARL scales rewards by 5 with an entropy weight of 1: the same policy objective as SAC's fixed α = 0.2 here.
name: suite_cheetah_vel
steps: 300000
eval_every: 10000
seeds: 3
# beta_presquash: 0.0, bootstrap_context: next: the hinge off and c' in every TD target, as these runs were
# made before each became LC-SAC's default (screens 14, 15)
base: {beta_presquash: 0.0, bootstrap_context: next, eval_episodes: 20, checkpoint_every: 25000, max_episode_steps: 200}
envs: [metarl/cheetah-vel-v5]
variants:
  oracle: {algo: sac, env_options: reveal=true}
  SAC: {algo: sac}
  LC-SAC: {algo: lcsac}   # seeds 0-1 are screens/critic_norm_vel.yaml's ln-first runs (the same configuration)
  # the defaults until screen 9: LayerNorm after every hidden layer of the critics (seed 0)
  LC-SAC-ln-all: {algo: lcsac, critic_layer_norm: "true", seeds: 1}
  # rsac's encoders without LC-SAC's tanh head (context_squash=auto for rsac), as Ni et al. feed the LSTM's output
  # on: with the tanh seed 1's actor context was dead by 9k steps (`saturated` 1.0, context_std 2e-5; seed 0 0.60)
  rsac: {algo: rsac, context_squash: none}
  SAC-history-3: {algo: sac, history_length: 3}
  # SAC with a LayerNorm critic after every layer (LC-SAC's until screen 9): on changing HalfCheetah physics it, not the context, was what helped
  SAC-ln: {algo: sac, critic_layer_norm: "true", seeds: 1}
  # LC-SAC without the LayerNorm critic: does the critic keep LC-SAC from learning to run here? (seed 0)
  LC-SAC-no-ln: {algo: lcsac, critic_layer_norm: "false", seeds: 1}
  # screen 10's hinge on the tanh's input (the gear row's LC-SAC-presquash-1): the defaults' seed 1 ends with
  # `saturated` 0.60 (the suite's limit 0.5); before the hinge can be a default it must hold this row's return
  LC-SAC-presquash-1: {algo: lcsac, beta_presquash: 1.0, seeds: 2}
  # LC-SAC's context without the tanh head (as rsac's, which leads here at 220k): does the squash cost LC-SAC
  # on a row where one hidden scalar is read off the reward? (InfoNCE's |c| is unbounded without it: see context_std)
  LC-SAC-no-squash: {algo: lcsac, context_squash: none, seeds: 2}
