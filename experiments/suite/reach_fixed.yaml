# The hidden-task suite, Meta-World reach with the object fixed (success rate): the README's Results row, with today's defaults (LC-SAC) against SAC, the
# oracle (SAC shown the hidden task), SAC on the last three raw transitions and recurrent SAC.
name: suite_reach_fixed
steps: 150000
eval_every: 10000
seeds: 3
base: {eval_episodes: 20, checkpoint_every: 25000}
envs: ["metaworld/reach-v3-10?object=fixed"]
roles: {sac: SAC, oracle: oracle, peer: rsac}
variants:
  oracle: {algo: sac, env_options: reveal=true}
  SAC: {algo: sac}
  LC-SAC: {algo: lcsac}
  SAC-history-3: {algo: sac, history_length: 3}
  rsac: {algo: rsac, seeds: 2}
