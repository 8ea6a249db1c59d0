# The hidden-task suite (issue 18), the changing-physics row: HalfCheetah whose six motors are each weakened
# by a hidden factor of their own, drawn log-uniformly from 0.1 to 1 every episode, so which joints can push
# is hidden. Chosen by experiments/suite/cheetah_dynamics_search.yaml: at 200k on 2 seeds the oracle ends at
# 1633 +- 199 against SAC's 1325 +- 34 (ahead on both seeds, 48 % on the AUC). The first candidate, masses
# and damping scaled 0.3:3, did not separate the oracle from SAC at 200k (seeds 2700-3000 apart); its runs
# and this file as it was are in docs/results/suite/cheetah_dynamics/.
# 10 evaluation episodes every 10k as in the search, so that its runs (SAC and oracle seeds 0-1, LC-SAC
# seed 0) are this grid's; the final checkpoints are read on 40 more (`lcsac eval RUN --episodes 40`).
name: suite_cheetah_gear
steps: 200000
eval_every: 10000
seeds: 3
# beta_presquash: 0.0, bootstrap_context: next: the hinge off and c' in every TD target, as these runs were
# made before each became LC-SAC's default (screens 14, 15)
base: {beta_presquash: 0.0, bootstrap_context: next, eval_episodes: 10, checkpoint_every: 20000}
envs: ["nonstationary/HalfCheetah-v5?params=gear&scale=0.1:1"]
variants:
  oracle: {algo: sac, env_options: reveal=true}
  SAC: {algo: sac}
  LC-SAC: {algo: lcsac}
  # screen 11 (docs/results/screens/README.md): the defaults' context dies in the warm-up burst here; the
  # hinge on the pre-squash activations keeps it alive at step 2000. Does it stay alive, and does it help?
  LC-SAC-presquash-1: {algo: lcsac, beta_presquash: 1.0, seeds: 2}
  # SAC with today's LC-SAC critic (LayerNorm after its first hidden layer; `summarize --targets` reads every
  # candidate against it too): what LC-SAC gains without its context; seed 0 of LC-SAC, its context dead
  # from step 2000, ends level with the oracle (1467 / 1435)
  SAC-ln: {algo: sac, critic_layer_norm: first, seeds: 2}
  # the oracle with that critic: the ceiling of the context's own share (`summarize --targets` reads
  # LC-SAC's gain over SAC-ln up to it); with the plain oracle above SAC-ln by 1638 against 1316 the share
  # would otherwise be read against a ceiling the LayerNorm critic may move
  oracle-ln: {algo: sac, env_options: reveal=true, critic_layer_norm: first, seeds: 2}
  rsac: {algo: rsac, seeds: 2}
  # seed 0 first (2026-12-23), seeds 1-2 on 2026-12-24
  SAC-history-3: {algo: sac, history_length: 3}
