# Screens 10-11 (docs/results/screens/README.md): the hinge on the squash's input (beta_presquash=1) keeps
# the context live on cheetah-vel (saturated 0 against 0.51 at 100k) and through HalfCheetah's warm-up with
# weakened motors (0 against 0.99). Before it can become a default it must not cost the rows where the
# defaults' contexts are already live: the three point rows, 50k, seeds 0-1, against the defaults' seeds 0-1
# (suite/point.yaml and pointgoal.yaml: the same configuration, not run again). Then reach and cheetah-vel.
name: presquash_points
steps: 50000
eval_every: 2000
seeds: 2
# bootstrap_context: next: c' in every TD target, as these runs were made before start became the default (screen 15)
base: {bootstrap_context: next, algo: lcsac, eval_episodes: 20, checkpoint_every: 10000}
envs:
  - lcsac/PointGoal-v0
  - lcsac/PointDynamics-v0
  - lcsac/PointDynamics-v0?every=25
variants:
  presquash-1: {beta_presquash: 1.0}
