# Paper Fig. 5: MuJoCo locomotion, LC-SAC vs SAC (PPO, DDPG and TD3 come with the SB3 baselines issue).
name: fig5_mujoco
steps: 1000000
eval_every: 10000
seeds: 5
envs: [mujoco/Hopper-v5, mujoco/HalfCheetah-v5, mujoco/Ant-v5, mujoco/Humanoid-v5]
variants:
  LC-SAC: {algo: lcsac}
  SAC: {algo: sac}
