# Screen 15 (docs/results/screens/README.md): which context V(s', ·) reads in the critic's target, on the
# point rows (50k, seeds 0-1) against screen 14's defaults' seeds 0-1 there (screens/presquash_points.yaml:
# the same configuration but for this field, not run again). `current` (c at both ends, PEARL's one z) brings
# LC-SAC's TD error on cheetah-vel down to the oracle's; `start` (c at an episode's first step, where the
# window is empty, c' elsewhere) does nearly as much and holds the point rows, and became the default.
name: bootstrap_points
steps: 50000
eval_every: 2000
seeds: 2
base: {algo: lcsac, eval_episodes: 20, checkpoint_every: 10000}
envs:
  - lcsac/PointGoal-v0
  - lcsac/PointDynamics-v0
  - lcsac/PointDynamics-v0?every=25
variants:
  bootstrap-current: {bootstrap_context: current}
  # c at an episode's first step only (where the window is empty), c' elsewhere
  # (seeds 2-4 on every row after it became the default; on PointGoal the issue's guard, a 5-seed mean >= -11)
  bootstrap-start: {bootstrap_context: start, seeds: 5}
scale: 1.0
