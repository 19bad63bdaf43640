# drlzoo trainer defaults: `python -m drlzoo.train algo=<name> env=<Name> key=value ...`
# Every key is checked against the dataclasses in drlzoo/config.py (and the algo's own
# dataclass), so a typo or a wrong type fails before training, naming the key.
defaults:
  - drlzoo_schema
  - _self_
  - algo: td3
  - env: HalfCheetah
  # Per-combination overrides, e.g. tuned/td3_HalfCheetah.yaml; applied when the file exists.
  - optional tuned: ${algo}_${env}

seed: 0                 # seeds torch, numpy, python, the envs, the sampler and the policy noise
total_steps: 1000000    # environment steps
device: auto            # auto (cuda if available) | cpu | cuda | cuda:<n>
threads: auto           # torch intra-op threads: auto (= 1, see runs.lifecycle.torch_threads) or N
precision: fp32        # fp32 | bf16: updates under bf16 autocast, fp32 weights (pays with native bf16 only)
eval:
  every: 5000           # env steps between deterministic evaluations (TD3 paper: 5000)
  episodes: 10          # episodes per evaluation (TD3 paper: 10)
  stop_return: null     # end training once an evaluation's mean return reaches this
  epsilon: 0.0          # random-action probability in evaluation (Atari: 0.05, Nature DQN)
  max_episode_steps: null  # cap on evaluation episodes (agent steps); null: the env's own
checkpoint:
  every: 100000         # env steps between checkpoints/last.pt writes; 0 = only at the end
  buffer: true          # store the replay buffer in the checkpoint
log:
  every: 1000           # env steps between loss/ and perf/ TensorBoard scalars
  progress: true        # console progress bar
  wandb: false          # mirror the config and the TensorBoard scalars to Weights & Biases
  wandb_project: drlzoo # W&B project
  wandb_entity: null    # W&B user or team; null: the account's default entity
  wandb_group: null     # W&B group; null: the sweep dir's name in a multirun (-m), else none
  wandb_tags: []        # W&B tags, e.g. [baseline,cpu]
  mlflow: false         # log params, metrics, summary.json and best.pt to MLflow
  mlflow_uri: null      # MLflow tracking URI; null: $MLFLOW_TRACKING_URI, else MLflow's default
  mlflow_experiment: drlzoo  # MLflow experiment (created if missing)
resume: null            # a run dir to continue from its last checkpoint (README: Long runs)

hydra:
  # drlzoo writes .hydra/ itself once it knows the run dir holds no earlier run (train.py).
  output_subdir: null
  job:
    chdir: false
    config:
      override_dirname:
        # Sweep run dirs are <Env>/<algo>/[<settings>/]seed<k>, so TensorBoard (and
        # drlzoo.plot) group jobs by env, algo and setting, the seed innermost. Keys that do
        # not change what is learned stay out of the name (sweeping them would put two jobs
        # in one dir, which the trainer refuses: the configs differ).
        exclude_keys: [algo, env, seed, sweep, threads, device, resume, log.progress,
                       log.every, eval.every, eval.episodes, checkpoint.every,
                       checkpoint.buffer, log.wandb, log.wandb_project, log.wandb_entity,
                       log.wandb_group, log.wandb_tags, log.mlflow, log.mlflow_uri,
                       log.mlflow_experiment]
  run:
    dir: runs/${env_name:${env.id}}/${algo.name}/${now:%Y-%m-%d_%H-%M-%S}_seed${seed}
  sweep:
    dir: runs/multirun/${now:%Y-%m-%d_%H-%M-%S}
    subdir: ${env_name:${env.id}}/${algo.name}/${sweep_variant:${hydra.job.override_dirname}}seed${seed}
