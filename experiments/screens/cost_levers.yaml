# Issue 18's cost target (LC-SAC <= 1.5 x SAC's time per env step): with today's first-layer LayerNorm critic,
# on a quiet machine, PointDynamics 1.42x, reach 1.57x, cheetah-vel 1.49x (README, Performance; the
# encoder's updates are about 0.3x of SAC's step, benchmarks/cost_breakdown.py). The two config-only levers on the encoder's share,
# screened in the loop on the three point rows before reach (50k, then metaworld/reach-v3-10?object=fixed
# at 50k against screen 8's runs): half the encoder updates per burst (250 of every 5000 steps, about
# -0.16x), or half the windows per update (InfoNCE and the decoders see 64 windows, about -0.12x).
# Today's defaults' own runs are screens/presquash_points.yaml's seeds 0-1 (the same configuration since
# screen 14), so they are not run again here. Not yet run.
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
