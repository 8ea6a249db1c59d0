# The hidden-task suite (issue 18): Meta-World reach with the object start fixed, so that nothing in the
# observation names the goal. Afterwards evaluate every final run on held-out goals:
#   lcsac eval RUN --episodes 40 --env "metaworld/reach-v3-10?object=fixed&test_tasks=held_out" --out RUN/heldout.json
name: suite_reach_fixed
steps: 150000
eval_every: 10000
seeds: 3
# beta_presquash: 0.0, bootstrap_context: next: the hinge off and c' in every TD target, as these runs were
# made before each became LC-SAC's default (screens 14, 15)
base: {beta_presquash: 0.0, bootstrap_context: next, eval_episodes: 20, checkpoint_every: 25000}
envs: ["metaworld/reach-v3-10?object=fixed"]
variants:
  oracle: {algo: sac, env_options: reveal=true}
  SAC: {algo: sac}
  LC-SAC: {algo: lcsac}
  # the defaults until screen 9: LayerNorm after every hidden layer of the critics, not the first only
  LC-SAC-ln-all: {algo: lcsac, critic_layer_norm: "true"}
  # the defaults before standardized state targets and the LayerNorm critic (seed 0, stopped at 60k)
  LC-SAC-raw-no-ln: {algo: lcsac, state_targets: raw, critic_layer_norm: "false", seeds: 1}
  rsac: {algo: rsac}
  SAC-history-3: {algo: sac, history_length: 3}
  # screen 9's other candidate: every layer with a tuned alpha (0.35 at 50k; seeds 0-1)
  LC-SAC-ln-autotune: {algo: lcsac, critic_layer_norm: "true", autotune_alpha: true, seeds: 2}
  # screens 10-13's hinge on the tanh's input: level on the point rows, cheetah-vel and the gear row, where it
  # keeps the context live; before it can be a default it must hold reach (seeds 0-1)
  LC-SAC-presquash-1: {algo: lcsac, beta_presquash: 1.0, seeds: 2}
