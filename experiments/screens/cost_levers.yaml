# Issue 18's cost target (LC-SAC <= 1.5 x SAC's time per env step): missed on PointDynamics, 1.56x on a quiet
# machine and 1.67x in CPU time next to two grids (benchmarks/cost_breakdown.py: the encoder's updates are
# 0.32x of SAC's step, the LayerNorm critic 0.2-0.29x). The two config-only levers on the encoder's share,
# screened in the loop on the three point rows before reach (50k, then metaworld/reach-v3-10?object=fixed
# at 50k against screen 8's runs): half the encoder updates per burst (250 of every 5000 steps, about
# -0.16x), or half the windows per update (InfoNCE and the decoders see 64 windows, about -0.12x).
# The defaults' own runs are seeds 0-1 of LC-SAC in suite/point.yaml and pointgoal.yaml (the same
# configuration), so they are not run again here. Not yet run.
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
