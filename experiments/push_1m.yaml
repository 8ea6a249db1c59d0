# The paper's headline, Meta-World push at a million steps, with today's defaults (not the paper preset,
# which collapses): first LC-SAC and SAC with the goal hidden and the object start fixed (as the suite's
# reach row), seed 0; then the oracle. Success on the training goals and on ML1's held-out goals
# (eval.csv's held_out_* columns) every 50k steps. Each run is 3-5 hours of a core; it resumes, so it can
# be carried across sittings (`lcsac run ... --only '*/LC-SAC/seed0'`).
name: push_1m
steps: 1000000
eval_every: 50000
seeds: 1
base: {eval_episodes: 20, checkpoint_every: 50000}
envs: ["metaworld/push-v3-10?object=fixed"]
roles: {sac: SAC, oracle: oracle}
variants:
  LC-SAC: {algo: lcsac}
  SAC: {algo: sac}
  oracle: {algo: sac, env_options: reveal=true}
