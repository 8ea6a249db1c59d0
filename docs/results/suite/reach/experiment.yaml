name: suite_reach_fixed
steps: 150000
eval_every: 10000
seeds: 3
base: {eval_episodes: 20, checkpoint_every: 25000}
envs: ["metaworld/reach-v3-10?object=fixed"]
variants:
  oracle: {algo: sac, env_options: reveal=true}
  SAC: {algo: sac}
  LC-SAC: {algo: lcsac}
  rsac: {algo: rsac}
  SAC-history-3: {algo: sac, history_length: 3}
scale: 1.0
