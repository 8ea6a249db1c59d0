name: metaworld_fixed_object
steps: 100000
eval_every: 10000
seeds: 3
base:
  eval_episodes: 10
  checkpoint_every: 10000
envs:
- metaworld/reach-v3-10?object=fixed
variants:
  oracle:
    algo: sac
    env_options: reveal=true
  SAC:
    algo: sac
  LC-SAC:
    algo: lcsac
scale: 1.0
