"""The names of a run directory's files, defined once (trainer, logger, checkpoint, CLI, grids, plots).

    config.yaml   the resolved Config            eval.csv, train.csv   the logs, one row per evaluation / log_every
    tb/           TensorBoard event files        checkpoint/           agent.pt, buffers.npz, meta.json
"""

CONFIG = "config.yaml"
EVAL = "eval.csv"
TRAIN = "train.csv"
TENSORBOARD = "tb"
CHECKPOINT = "checkpoint"
PROBE = "probe.json"  # the last `lcsac probe` of the run (probe_r2, probe_floor with --floor)
FAILED = "failed.json"  # a grid run that raised: its error, so that summaries skip it and reruns retry it
TMP, OLD = ".tmp", ".old"  # a checkpoint being written, and the previous one until the swap is done

# Inside a checkpoint directory.
AGENT = "agent.pt"
BUFFERS = "buffers.npz"
META = "meta.json"

RUN_FILES = (CONFIG, EVAL, TRAIN, TENSORBOARD, CHECKPOINT, CHECKPOINT + OLD, CHECKPOINT + TMP, FAILED,
             PROBE)
