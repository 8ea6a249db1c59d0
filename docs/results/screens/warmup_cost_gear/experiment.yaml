# Screen 16 on HalfCheetah with each motor weakened (docs/results/screens/README.md), where the warm-up burst
# once killed the context (screen 11): a 1000-update warm-up against screens/bootstrap_gear.yaml's
# bootstrap-start seeds (today's defaults, not run again here), seed 0 first.
name: warmup_cost_gear
steps: 200000
eval_every: 10000
seeds: [0, 1]
base: {algo: lcsac, eval_episodes: 10, checkpoint_every: 20000}
envs: ["nonstationary/HalfCheetah-v5?params=gear&scale=0.1:1"]
variants:
  warmup-1000: {context_warmup_updates: 1000}
scale: 1.0
