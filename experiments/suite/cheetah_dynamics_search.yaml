# Issue 18, the changing-physics row: first find a range of HalfCheetah physics where the oracle (the
# scale factors revealed) beats SAC by >= 15 % at 100k steps, 1 seed (a first look at 60k with
# mass,damping 0.3:3 gave SAC 6 +- 30, oracle 429 +- 555). Each tried range is one env here.
# mass,damping 0.3:3 passed at 100k (oracle 41 % ahead) and then did not separate at 200k on 2 seeds
# (docs/results/suite/README.md): heavier or more damped bodies change how hard the task is more than
# which action is best. gear 0.1:1 weakens each motor by a factor of its own (10-100 % of its strength),
# so which joints to rely on is hidden: the "crippled joint" family.
name: cheetah_dynamics_search
steps: 100000
eval_every: 10000
seeds: 1
base: {eval_episodes: 10, checkpoint_every: 20000}
envs:
  - nonstationary/HalfCheetah-v5?params=mass,damping&scale=0.3:3
  - nonstationary/HalfCheetah-v5?params=gear&scale=0.1:1
variants:
  SAC: {algo: sac}
  oracle: {algo: sac, env_options: reveal=true}
