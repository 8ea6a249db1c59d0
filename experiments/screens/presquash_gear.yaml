# Screen 11 (docs/results/screens/README.md): on HalfCheetah with each motor weakened by its own factor the
# default LC-SAC's context dies in the warm-up burst (saturated 0.99 at step 2000, dead for 200k) and
# beta_presquash=1 keeps it live at step 2000 (saturated 0, context_std 0.19). In the loop at the suite's
# 200k, 2 seeds, against the defaults (seed 0 ran in the changing-physics search, the same configuration:
# copy results/cheetah_search_gear_lc's run in as `defaults/seed0` to skip it). Not yet run.
name: presquash_gear
steps: 200000
eval_every: 10000
seeds: 2
base: {algo: lcsac, eval_episodes: 10, checkpoint_every: 20000}
envs:
  - nonstationary/HalfCheetah-v5?params=gear&scale=0.1:1
variants:
  defaults: {}
  presquash-1: {beta_presquash: 1.0}
