name: cheetah_dynamics_search
steps: 100000
eval_every: 10000
seeds: 1
base:
  eval_episodes: 10
  checkpoint_every: 20000
envs:
- nonstationary/HalfCheetah-v5?params=mass,damping&scale=0.3:3
- nonstationary/HalfCheetah-v5?params=gear&scale=0.1:1
variants:
  SAC:
    algo: sac
  oracle:
    algo: sac
    env_options: reveal=true
scale: 1.0
