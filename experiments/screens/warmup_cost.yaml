# Screen 16 (docs/results/screens/README.md): a shorter warm-up, the one cost lever the encoder still has that
# cost_levers.yaml did not price. The encoder's 2000 warm-up updates are a fixed cost of every run (42-48 s,
# 0.84 ms a step over 50k: a whole PointDynamics run 1.53x SAC's, 1.40x a step by step_cost.py).
# Point rows at 50k, seeds 0-1 (PointGoal 0-4), against screen 15's bootstrap-start seeds (today's defaults, not
# run again here); reach-fixed and the gear row in warmup_cost_reach.yaml and warmup_cost_gear.yaml (seed 0).
# It costs PointGoal on 4 seeds of 5, so the warm-up stays at 2000.
name: warmup_cost
steps: 50000
eval_every: 2000
seeds: 2
base: {algo: lcsac, eval_episodes: 20, checkpoint_every: 10000}
envs:
  - lcsac/PointGoal-v0
  - lcsac/PointDynamics-v0
  - lcsac/PointDynamics-v0?every=25
variants:
  # seeds 2-4 on PointGoal only (its seed 1 trailed the defaults' from 22k on; the defaults have 5 seeds there)
  warmup-1000: {context_warmup_updates: 1000, seeds: 5}
