# The built-in hidden-goal task: LC-SAC (the defaults) against the oracle (the goal revealed), SAC, the
# simplest baseline that could win (SAC on the last 3 raw transitions), the paper's preset and its frozen
# random encoder (what the released code ran), the defaults before the state decoder, and recurrent SAC
# (rsac: actor and critics with encoders of their own, trained by the SAC losses alone). The paper's preset is the slow one: 3 seeds, and it runs last.
name: pointgoal
steps: 50000
eval_every: 2000
seeds: 5
# beta_presquash: 0.0, bootstrap_context: next: the hinge off and c' in every TD target, as these runs were
# made before each became LC-SAC's default (screens 14, 15)
base: {beta_presquash: 0.0, bootstrap_context: next, eval_episodes: 20, checkpoint_every: 10000}
envs: [lcsac/PointGoal-v0]
variants:
  LC-SAC: {algo: lcsac}
  # the defaults until screen 9: LayerNorm after every hidden layer of the critics, not the first only
  LC-SAC-ln-all: {algo: lcsac, critic_layer_norm: "true"}
  # the other candidate of screen 9: every layer with a tuned alpha (seeds 0-1)
  LC-SAC-ln-autotune: {algo: lcsac, critic_layer_norm: "true", autotune_alpha: true, seeds: 2}
  # the defaults before standardized state targets and the LayerNorm critic (reach's screen 8)
  LC-SAC-raw-no-ln: {algo: lcsac, state_targets: raw, state_var_floor: 0.0, critic_layer_norm: "false"}
  # the defaults before the state decoder (screen 7)
  LC-SAC-before: {algo: lcsac, beta_state: 0.0, critic_layer_norm: "false"}
  SAC-history-3: {algo: sac, history_length: 3}
  SAC: {algo: sac}
  rsac: {algo: rsac, context_squash: tanh}   # what the published runs ran with (auto is none for rsac now)
  oracle: {algo: sac, env_options: reveal=true}
  LC-SAC-paper-frozen-encoder: {algo: lcsac, preset: paper, freeze_encoder: true}
  LC-SAC-paper: {algo: lcsac, preset: paper, seeds: 3}   # 28 min a run on one core
