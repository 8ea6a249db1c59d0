# Paper Fig. 5: MuJoCo locomotion, LC-SAC vs SAC vs PPO, DDPG, TD3 (Stable-Baselines3 defaults; the paper
# used Spinning Up's defaults). The baselines need: pip install 'lcsac[bench]'.
# The paper's LC-SAC (preset: paper); drop the preset to run the lcsac defaults.
name: fig5_mujoco
steps: 1000000
eval_every: 10000
seeds: 5
base: {preset: paper}
envs: [mujoco/Hopper-v5, mujoco/HalfCheetah-v5, mujoco/Ant-v5, mujoco/Humanoid-v5]
variants:
  LC-SAC: {algo: lcsac}
  SAC: {algo: sac}
  PPO: {algo: sb3-ppo}
  DDPG: {algo: sb3-ddpg}
  TD3: {algo: sb3-td3}
