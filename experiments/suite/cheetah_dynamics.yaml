# The hidden-task suite, HalfCheetah with each motor weakened by a hidden factor: the README's Results row, with today's defaults (LC-SAC) against SAC, the
# oracle (SAC shown the hidden task), SAC on the last three raw transitions and recurrent SAC.
name: suite_cheetah_gear
steps: 200000
eval_every: 10000
seeds: 3
base: {eval_episodes: 10, checkpoint_every: 20000}
envs: ["nonstationary/HalfCheetah-v5?params=gear&scale=0.1:1"]
roles: {sac: SAC, oracle: oracle, peer: rsac, sac_ln: SAC-ln, oracle_ln: oracle-ln}
variants:
  oracle: {algo: sac, env_options: reveal=true}
  SAC: {algo: sac}
  LC-SAC: {algo: lcsac}
  SAC-history-3: {algo: sac, history_length: 3}
  rsac: {algo: rsac, seeds: 2}
  # SAC with LC-SAC's critic (LayerNorm after its first hidden layer): what LC-SAC gains without its context
  SAC-ln: {algo: sac, critic_layer_norm: first, seeds: 2}
  oracle-ln: {algo: sac, env_options: reveal=true, critic_layer_norm: first, seeds: 2}
