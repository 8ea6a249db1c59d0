# Issue 18's cost target (LC-SAC <= 1.5 x SAC's time per env step). Priced over whole encoder bursts on a
# quiet machine (README, Performance, 2026-12-23; the earlier 4000-step tables counted the encoder at 1.25x its
# share), today's defaults cost PointDynamics 1.56x, reach 1.49x, cheetah-vel 1.44x, the gear row 1.47x; half
# the encoder updates per burst (250 of every 5000 steps) 1.32-1.48x, half the windows per update (InfoNCE and
# the decoders see 64) 1.28-1.41x, both 1.20-1.28x. Screened in the loop on the three point rows, 50k, seeds
# 0-1, against screens/bootstrap_points.yaml's bootstrap-start seeds 0-1 (today's defaults, the same
# configuration since screen 15, so not run again here; docs/results/screens/README.md): every lever costs
# PointGoal's return on both seeds, so none is a default (half the updates is level on the two dynamics rows:
# a task that hides only dynamics can take it). Not run: `both` on seed 1 of the dynamics rows,
# `context-batch-64` on PointDynamics and on every-25 seed 1.
name: cost_levers
steps: 50000
eval_every: 2000
seeds: 2
base: {algo: lcsac, eval_episodes: 20, checkpoint_every: 10000}
envs:
  - lcsac/PointDynamics-v0
  - lcsac/PointDynamics-v0?every=25
  - lcsac/PointGoal-v0
variants:
  encoder-updates-0.05: {context_updates_per_step: 0.05}
  context-batch-64: {context_batch_size: 64}
  # from this CPU's parts (README, Performance) half the updates alone would leave PointDynamics at about 1.52x,
  # cheetah-vel 1.58x and the gear row 1.56x (reach 1.36x); with half the windows too 1.41-1.47x (reach 1.26x)
  # if an update's cost halved with its windows (less: on the AVX-512 machine half the windows saved 0.3 ms
  # a step where half the updates saved 0.5)
  both: {context_updates_per_step: 0.05, context_batch_size: 64}
scale: 1.0
