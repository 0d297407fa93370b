"""Predicts and evaluates a dataset of ERP frames on a Dask cluster.

usage: sphereocc_dask.py --weights W.safetensors --images DIR --gt DIR --out DIR
                         [--shards N] [--protocol surroundocc|occ3d] [--eval-arg ARG]...
                         [--scheduler ADDRESS | --workers N] [--threads N] [--retries R]
                         [--run PROGRAM] [--eval PROGRAM]

Splits the frames into N shards (sphereocc-run's and sphereocc-eval's
--shard k/n) and runs, as Dask tasks on the cluster's workers:
  1. `sphereocc-run --images DIR --out OUT/pred --shard k/N` for every shard;
  2. once every prediction exists, `sphereocc-eval --gt DIR --pred OUT/pred
     --shard k/N --json OUT/reports/shard-k-of-N.json` for every shard;
then, on this machine, `sphereocc-eval merge` into OUT/report.json (equal
byte for byte to one sphereocc-eval over the whole dataset) and prints the
merged table. A task whose program exits non-zero is retried up to R times
(Dask's retries, default 2), on any worker; sphereocc-run resumes, so a
retry redoes only the frames without an output. Exit status 0 on success,
1 when a shard still fails after its retries (the programs' stderr is
printed), 2 on bad usage.

Cluster: --scheduler ADDRESS (e.g. tcp://head:8786, started with
`dask-scheduler` and `dask-worker`) uses a running cluster; otherwise a
LocalCluster of --workers processes (default 2) with one Dask thread each.
--threads is each sphereocc-run's and sphereocc-eval's thread count
(default 1). Every worker must see the same paths: the programs, the
weights, the dataset and OUT live on a shared file system. --run and --eval
name the programs (default: sphereocc-run and sphereocc-eval on PATH).
"""
import argparse
import os
import shutil
import subprocess
import sys


class shard_failed(RuntimeError):
    pass


def run_program(command, what):
    """Runs a command on a worker. Returns: its stderr; raises shard_failed on a non-zero exit."""
    r = subprocess.run(command, capture_output=True, text=True)
    if r.returncode != 0:
        raise shard_failed(f"{what}: {os.path.basename(command[0])} exited {r.returncode}\n{r.stderr.strip()}")
    return r.stderr


def predict_shard(run, weights, images, pred, k, n, threads):
    return run_program([run, "--weights", weights, "--images", images, "--out", pred, "--shard", f"{k}/{n}",
                        "--threads", str(threads), "--quiet"], f"predicting shard {k}/{n}")


def evaluate_shard(evaluate, protocol, gt, pred, report, k, n, threads, extra, *predictions):
    """`predictions` are the prediction tasks' results: passing them makes Dask wait for every shard."""
    run_program([evaluate, "--protocol", protocol, "--gt", gt, "--pred", pred, "--json", report, "--shard", f"{k}/{n}",
                 "--threads", str(threads), "--quiet", *extra], f"evaluating shard {k}/{n}")
    return report


def parse_args(argv):
    p = argparse.ArgumentParser(description="SphereOcc predictions and metrics of a dataset on a Dask cluster.")
    p.add_argument("--weights", required=True)
    p.add_argument("--images", required=True, help="the ERP images (searched recursively)")
    p.add_argument("--gt", required=True, help="the ground truth, as sphereocc-eval --gt takes it")
    p.add_argument("--out", required=True, help="pred/, reports/ and report.json go here")
    p.add_argument("--shards", type=int, default=None, help="default: 4 per worker")
    p.add_argument("--protocol", default="surroundocc", choices=["surroundocc", "occ3d"])
    p.add_argument("--eval-arg", action="append", default=[], help="passed on to sphereocc-eval (repeatable)")
    where = p.add_mutually_exclusive_group()
    where.add_argument("--scheduler", help="address of a running Dask scheduler")
    where.add_argument("--workers", type=int, default=2, help="LocalCluster worker processes (default 2)")
    p.add_argument("--threads", type=int, default=1, help="threads of each sphereocc-run and sphereocc-eval")
    p.add_argument("--retries", type=int, default=2)
    p.add_argument("--run", default="sphereocc-run")
    p.add_argument("--eval", default="sphereocc-eval")
    a = p.parse_args(argv)
    for name in ("workers", "threads"):
        if getattr(a, name) < 1:
            p.error(f"--{name} needs a positive number")
    if a.retries < 0:
        p.error("--retries needs a number >= 0")
    if a.shards is not None and a.shards < 1:
        p.error("--shards needs a positive number")
    for name in ("run", "eval"):
        found = shutil.which(getattr(a, name))
        if found is None:
            p.error(f"--{name}: no program {getattr(a, name)}")
        setattr(a, name, os.path.abspath(found))
    for name in ("weights", "images", "gt", "out"):
        setattr(a, name, os.path.abspath(getattr(a, name)))
    return a


def main(argv=None):
    a = parse_args(sys.argv[1:] if argv is None else argv)
    from dask.distributed import Client, LocalCluster

    if a.scheduler:
        client = Client(a.scheduler)
        workers = max(1, len(client.scheduler_info()["workers"]))
    else:
        cluster = LocalCluster(n_workers=a.workers, threads_per_worker=1, processes=True, dashboard_address=None)
        client = Client(cluster)
        workers = a.workers
    n = a.shards or 4 * workers
    pred, reports = os.path.join(a.out, "pred"), os.path.join(a.out, "reports")
    os.makedirs(pred, exist_ok=True)
    os.makedirs(reports, exist_ok=True)
    print(f"sphereocc_dask: {n} shards on {workers} workers ({client.scheduler.address})", file=sys.stderr)
    try:
        predicted = [client.submit(predict_shard, a.run, a.weights, a.images, pred, k, n, a.threads,
                                   key=f"predict-{k}-of-{n}", retries=a.retries, pure=False) for k in range(1, n + 1)]
        evaluated = [client.submit(evaluate_shard, a.eval, a.protocol, a.gt, pred,
                                   os.path.join(reports, f"shard-{k}-of-{n}.json"), k, n, a.threads, a.eval_arg,
                                   *predicted, key=f"evaluate-{k}-of-{n}", retries=a.retries, pure=False)
                     for k in range(1, n + 1)]
        shard_reports = client.gather(evaluated)
    except Exception as e:  # a task's shard_failed, unpickled on this side as the worker raised it
        print(f"sphereocc_dask: {e}", file=sys.stderr)
        return 1
    finally:
        client.close()
        if not a.scheduler:
            cluster.close()
    merged = os.path.join(a.out, "report.json")
    r = subprocess.run([a.eval, "merge", "--json", merged, *shard_reports], capture_output=True, text=True)
    sys.stdout.write(r.stdout)
    if r.returncode != 0:
        print(f"sphereocc_dask: merging the shard reports failed\n{r.stderr.strip()}", file=sys.stderr)
        return 1
    print(f"sphereocc_dask: predictions in {pred}, merged report {merged}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
