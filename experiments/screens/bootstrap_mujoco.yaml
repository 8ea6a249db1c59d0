# Screen 15's candidate where nothing is hidden: plain HalfCheetah (the suite's control row,
# suite/mujoco_plain.yaml, whose target is LC-SAC >= 0.9 x SAC). c in the TD target at an episode's first step
# only (bootstrap_context=start): one target in 1000 here. Read against that file's LC-SAC-presquash-1 seed 4
# (today's hinge, c' at every step: 5224 at 200k) at each evaluation; 10 evaluation episodes every 10k as there.
name: bootstrap_mujoco
steps: 200000
eval_every: 10000
seeds: [0, 1, 2, 3, 4]   # HalfCheetah-v5 seed 4 first (read against the hinge's seed 4), then seeds 0-3; Hopper-v5 seeds 0-2,
# the seeds suite/mujoco_plain.yaml's SAC ran there
base: {algo: lcsac, eval_episodes: 10, checkpoint_every: 25000}
envs: [HalfCheetah-v5, Hopper-v5]
variants:
  bootstrap-start: {bootstrap_context: start}
