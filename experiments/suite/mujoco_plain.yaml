# The hidden-task suite's rows where nothing is hidden: LC-SAC must cost no return against SAC.
name: suite_mujoco_plain
steps: 200000
eval_every: 10000
seeds: 5   # Hopper-v5 ran 3
base: {eval_episodes: 10, checkpoint_every: 25000}
envs: [HalfCheetah-v5, Hopper-v5]
roles: {sac: SAC}
variants:
  SAC: {algo: sac}
  LC-SAC: {algo: lcsac}
