"""Trains the reference SphereOcc on frames that sphereocc-sim generates on the fly.

  train.py --sim build/release/apps/sim/sphereocc-sim --out DIR [--config tools/train/train_config.json]
           [--iterations N] [--seed S] [--threads 1] [--frames K] [--checkpoint-minutes M]
           [--resume] [--stop-after I]

Iteration i trains on training frame i (frames.training_frame; with --frames K
on frame i mod K), batch 1. Losses: losses.occupancy_loss on the four
decoder stages, class weights from the voxel counts of the first
--weight-frames training frames. AdamW (lr 5e-4, weight decay 0.01), linear
warm-up over the first 5 % of iterations from lr/3, then cosine to lr/1000
(upstream's schedule shape; upstream's lr is 2e-4 for 24 epochs, ours is higher
for a run of a few hundred frames), gradient norm clipped at 35. Deterministic given
--seed and --threads: the initialisation is init.initialise(seed), the data
depends only on the iteration, torch runs deterministic algorithms.

Writes DIR/checkpoint.pt (every --checkpoint-minutes and at the end or at
--stop-after; --resume continues from it), DIR/loss.csv and DIR/loss.png,
and at the end DIR/weights.safetensors, whose provenance says what they are.
Progress: one line per --log-every iterations with the loss, s/iteration and ETA.
"""
import argparse
import math
import os
import subprocess
import sys
import time

import numpy as np
import torch

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
sys.path.insert(0, os.path.join(HERE, "..", "reference"))
import frames  # noqa: E402
import losses  # noqa: E402
import plot  # noqa: E402
from sphereocc_ref import config as config_module  # noqa: E402
from sphereocc_ref import images, init, store  # noqa: E402
from sphereocc_ref.model import SphereOcc  # noqa: E402

LR, WEIGHT_DECAY, CLIP, WARMUP_SHARE, WARMUP_RATIO, MIN_LR_RATIO = 5e-4, 0.01, 35.0, 0.05, 1 / 3, 1e-3


def learning_rate_factor(step, total):
    """Returns: the factor on LR at optimiser step `step` of `total` (warm-up, then cosine to MIN_LR_RATIO)."""
    warmup = max(1, int(WARMUP_SHARE * total))
    if step < warmup:
        return WARMUP_RATIO + (1 - WARMUP_RATIO) * step / warmup
    t = (step - warmup) / max(1, total - warmup)
    return MIN_LR_RATIO + (1 - MIN_LR_RATIO) * 0.5 * (1 + math.cos(math.pi * min(t, 1.0)))


def commit():
    try:
        return subprocess.run(["git", "-C", HERE, "rev-parse", "--short=12", "HEAD"], capture_output=True, text=True,
                              check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def provenance(iterations, seed, frame_count, commit_id):
    frames_text = f"{frame_count} frames repeated" if frame_count else "one new frame per iteration"
    return (f"trained on synthetic scenes (sphereocc-sim, training seeds from {frames.TRAIN_SEED_BASE}, "
            f"{frames_text}), {iterations} iterations, commit {commit_id}, seed {seed}; "
            "not the paper's weights")


def frame(args, config, i):
    index = i % args.frames if args.frames else i
    seed, category = frames.training_frame(index)
    image, rows = frames.load_frame(args.sim, seed, category, config.image_width, config.image_height)
    return images.normalise(image, config), rows


def voxel_counts(args, config):
    counts = np.zeros(config.num_classes, np.int64)
    for i in range(args.weight_frames):
        _, rows = frame(args, config, i)
        volume = frames.dense_labels(rows)
        counts += np.bincount(volume.ravel(), minlength=config.num_classes)[:config.num_classes]
    return counts


def save_checkpoint(path, state):
    tmp = path + ".part"
    torch.save(state, tmp)
    os.replace(tmp, path)


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--sim", required=True)
    p.add_argument("--out", required=True)
    p.add_argument("--config", default=os.path.join(HERE, "train_config.json"))
    p.add_argument("--iterations", type=int, default=1500)
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--threads", type=int, default=1)
    p.add_argument("--frames", type=int, default=0, help="cycle over the first K training frames (0: no repeat)")
    p.add_argument("--weight-frames", type=int, default=10)
    p.add_argument("--checkpoint-minutes", type=float, default=10.0)
    p.add_argument("--log-every", type=int, default=10)
    p.add_argument("--resume", action="store_true")
    p.add_argument("--stop-after", type=int, default=0, help="checkpoint and exit after this iteration")
    args = p.parse_args()
    if args.iterations < 1 or args.threads < 1 or args.weight_frames < 1 or args.frames < 0:
        p.error("--iterations, --threads, --weight-frames need >= 1 and --frames >= 0")

    started_at = commit()  # the code the run started from, not what HEAD is when it ends
    torch.set_num_threads(args.threads)
    torch.use_deterministic_algorithms(True)
    torch.manual_seed(args.seed)
    os.makedirs(args.out, exist_ok=True)
    checkpoint_path = os.path.join(args.out, "checkpoint.pt")
    config = config_module.load(args.config)
    model = SphereOcc(config)
    init.initialise(model, args.seed)
    model.train()
    trainable = [q for q in model.parameters() if q.requires_grad]
    optimiser = torch.optim.AdamW(trainable, lr=LR, weight_decay=WEIGHT_DECAY)
    scheduler = torch.optim.lr_scheduler.LambdaLR(optimiser, lambda s: learning_rate_factor(s, args.iterations))
    start, history = 0, []
    if args.resume:
        state = torch.load(checkpoint_path)
        if state["config"] != config.to_json() or state["seed"] != args.seed or state["iterations"] != args.iterations:
            sys.exit(f"train.py: {checkpoint_path} was made with another config, seed or iteration count")
        model.load_state_dict(state["model"])
        optimiser.load_state_dict(state["optimiser"])
        scheduler.load_state_dict(state["scheduler"])
        start, history, counts = state["iteration"], state["history"], state["counts"]
        torch.set_rng_state(state["rng"])
    else:
        counts = voxel_counts(args, config)
    weights = losses.class_weights(counts)
    print(f"train.py: {args.iterations} iterations from {start}, seed {args.seed}, {args.threads} threads, "
          f"class weights {np.round(weights.numpy(), 3).tolist()}", flush=True)

    def checkpoint(iteration):
        save_checkpoint(checkpoint_path, {
            "model": model.state_dict(), "optimiser": optimiser.state_dict(), "scheduler": scheduler.state_dict(),
            "iteration": iteration, "history": history, "counts": counts, "rng": torch.get_rng_state(),
            "config": config.to_json(), "seed": args.seed, "iterations": args.iterations})
        with open(os.path.join(args.out, "loss.csv"), "w", encoding="utf-8") as f:
            f.write("iteration,loss,stage0,stage1,stage2,stage3,lr\n")
            for row in history:
                f.write(",".join(f"{v:.6g}" for v in row) + "\n")
        plot.write_png(os.path.join(args.out, "loss.png"), plot.loss_curve([row[1] for row in history]))

    began, last_checkpoint = time.monotonic(), time.monotonic()
    end = args.stop_after if args.stop_after else args.iterations
    for i in range(start, min(end, args.iterations)):
        image, rows = frame(args, config, i)
        total, parts = losses.occupancy_loss(model(image), rows, weights, frames.GRID)
        optimiser.zero_grad(set_to_none=True)
        total.backward()
        torch.nn.utils.clip_grad_norm_(trainable, CLIP)
        lr = optimiser.param_groups[0]["lr"]
        optimiser.step()
        scheduler.step()
        history.append([i, total.item()] + [q.item() for q in parts] + [lr])
        done = i + 1 - start
        if done % args.log_every == 0 or i + 1 == end:
            per = (time.monotonic() - began) / done
            recent = np.mean([row[1] for row in history[-args.log_every:]])
            print(f"iteration {i + 1}/{args.iterations}  loss {recent:.4f}  lr {lr:.2e}  {per:.2f} s/it  "
                  f"ETA {per * (args.iterations - i - 1) / 60:.1f} min", flush=True)
        if time.monotonic() - last_checkpoint > 60 * args.checkpoint_minutes:
            checkpoint(i + 1)
            last_checkpoint = time.monotonic()
    finished = min(end, args.iterations)
    checkpoint(finished)
    if finished == args.iterations:
        model.provenance = provenance(args.iterations, args.seed, args.frames, started_at)
        store.save(os.path.join(args.out, "weights.safetensors"), model)
        print(f"train.py: wrote {os.path.join(args.out, 'weights.safetensors')}: {model.provenance}", flush=True)


if __name__ == "__main__":
    main()
