# Issue 18, the changing-physics row: first find a range of HalfCheetah physics where the oracle (the
# scale factors revealed) beats SAC by >= 15 % at 100k steps, 1 seed (a first look at 60k with
# mass,damping 0.3:3 gave SAC 6 +- 30, oracle 429 +- 555). Each tried range is one env here.
name: cheetah_dynamics_search
steps: 100000
eval_every: 10000
seeds: 1
base: {eval_episodes: 10, checkpoint_every: 20000}
envs:
  - nonstationary/HalfCheetah-v5?params=mass,damping&scale=0.3:3
variants:
  SAC: {algo: sac}
  oracle: {algo: sac, env_options: reveal=true}
