# Screen 15 (docs/results/screens/README.md): one context for both ends of the critic's backup
# (bootstrap_context=current, PEARL's one z for s and s') brings LC-SAC's TD error on cheetah-vel down to the
# oracle's (1.1-1.6 against 10-20 with c'). Before it can become a default it must hold the point rows: 50k,
# seeds 0-1, against today's defaults' seeds 0-1 there (screens/presquash_points.yaml: the same
# configuration, not run again).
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
  # (seeds 2-4 on PointGoal after it became the default: the issue's guard, a 5-seed mean >= -11)
  bootstrap-start: {bootstrap_context: start, seeds: 5}
scale: 1.0
