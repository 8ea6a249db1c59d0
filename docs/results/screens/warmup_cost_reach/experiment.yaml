# Screen 16 on reach with the object fixed (docs/results/screens/README.md): a 1000-update warm-up against
# screens/bootstrap_reach.yaml's bootstrap-start seeds (today's defaults, not run again here), seed 0 first.
name: warmup_cost_reach
steps: 150000
eval_every: 10000
seeds: [0, 1]
base: {algo: lcsac, eval_episodes: 20, checkpoint_every: 25000}
envs: ["metaworld/reach-v3-10?object=fixed"]
variants:
  warmup-1000: {context_warmup_updates: 1000}
scale: 1.0
