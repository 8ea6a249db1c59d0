# Issue 18's cost target (LC-SAC <= 1.5 x SAC's time per env step): with today's defaults, CPU time per env
# step on this 2-core machine, one thread, PointDynamics 1.75x, reach 1.56x, cheetah-vel 1.79x, gear row 1.75x
# on 2026-12-22, 1.37x, 1.37x, 1.87x, 1.86x on 2026-12-23 (README, Performance; the encoder's updates are 0.39-0.45x of SAC's step, benchmarks/cost_breakdown.py).
# The two config-only levers on the encoder's share,
# screened in the loop on the three point rows before reach (50k, then metaworld/reach-v3-10?object=fixed
# at 50k against screen 8's runs): half the encoder updates per burst (250 of every 5000 steps, about
# -0.16x), or half the windows per update (InfoNCE and the decoders see 64 windows, about -0.12x).
# Today's defaults' own runs are screens/bootstrap_points.yaml's bootstrap-start seeds 0-1 (the same
# configuration since screen 15), so they are not run again here. Run so far (2026-12-23): `both` on
# PointDynamics seed 0, PointGoal seeds 0-1 and every-25 seed 0 (docs/results/screens/cost_levers): it costs
# return on PointGoal and every-25; the single levers are not run.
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
