name: metaworld_hidden_goal
steps: 100000
eval_every: 10000
seeds: 3
base:
  eval_episodes: 10
  checkpoint_every: 10000
envs:
- metaworld/reach-v3-10
- metaworld/push-v3-10
variants:
  oracle:
    algo: sac
    env_options: reveal=true
  SAC:
    algo: sac
  LC-SAC:
    algo: lcsac
scale: 1.0
