"""Held-out evaluation of a trained network and the two baselines with sphereocc-eval.

  evaluate.py --sim SIM --run RUN --eval EVAL --out DIR [--weights W.safetensors]...
              [--frames 50] [--prior-frames 100] [--config tools/train/train_config.json]

Generates held-out frames 0 .. --frames-1 (frames.heldout_frame: seeds never
used in training, the five categories in turn) at the network's input size
into DIR/frames/<category>/<key>/ and their complete ground truth into
DIR/gt/<category>/<key>.npy. Predictions, one directory per model under
DIR/pred/<name>/<category>/<key>.npy:
  prior      the most frequent class per voxel over training frames
             0 .. --prior-frames-1 (ties to the smaller class id);
  untrained  the network of --config at the trainer's initialisation
             (init.initialise with --seed, what training starts from), via sphereocc-run;
  <stem>     each --weights file, via sphereocc-run.
Scores: sphereocc-eval in both protocols on all frames and on each
category, tables in DIR/<protocol>.<name>.<category|all>.txt and JSON beside
them. surroundocc: the complete ground truth as sparse rows. occ3d: the same
labels mapped to Occ3D's classes (UNIFIED_TO_OCC3D, as metrics/protocol.hpp's
unified_to_occ3d; empty = free) in DIR/gt_occ3d/<category>/<key>/labels.npz,
evaluated inside the frame's camera_mask.npy, predictions mapped alike.
Outputs already present (frames, prior.npy, predictions) are reused, so a
second run with more --weights only adds those.
"""
import argparse
import os
import shutil
import subprocess
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import frames  # noqa: E402

# Our classes 0..9 (empty, person, vehicle, bike, building, vegetation, pillar,
# road, surface, others) -> Occ3D-nuScenes ids (free 17, pedestrian 7, car 4,
# bicycle 2, manmade 15, vegetation 16, barrier 1, driveable_surface 11,
# sidewalk 13, others 0).
UNIFIED_TO_OCC3D = np.array([17, 7, 4, 2, 15, 16, 1, 11, 13, 0], np.uint8)


def per_voxel_prior(sim, count, width, height, classes=10):
    """Returns: the (200, 200, 16) uint8 most frequent class per voxel over training frames 0 .. count-1."""
    votes = np.zeros(frames.GRID + (classes,), np.uint16)
    for i in range(count):
        seed, category = frames.training_frame(i)
        _, rows = frames.load_frame(sim, seed, category, width, height)
        volume = frames.dense_labels(rows)
        np.add.at(votes, (*np.indices(frames.GRID), volume), 1)
    return votes.argmax(axis=-1).astype(np.uint8)


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    for name in ("--sim", "--run", "--eval", "--out"):
        p.add_argument(name, required=True)
    p.add_argument("--weights", action="append", default=[])
    p.add_argument("--frames", type=int, default=50)
    p.add_argument("--prior-frames", type=int, default=100)
    p.add_argument("--config", default=os.path.join(HERE, "train_config.json"))
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--threads", type=int, default=2)
    args = p.parse_args()
    if args.frames < 1 or args.prior_frames < 1:
        p.error("--frames and --prior-frames need >= 1")
    sys.path.insert(0, os.path.join(HERE, "..", "reference"))
    from sphereocc_ref import config as config_module
    config = config_module.load(args.config)
    w, h = config.image_width, config.image_height

    held = []
    for j in range(args.frames):
        seed, category = frames.heldout_frame(j)
        key = f"{category}-{seed}"
        d = os.path.join(args.out, "frames", category, key)
        if not os.path.exists(os.path.join(d, "gt_complete.npy")):
            frames.render(args.sim, seed, category, w, h, d)
        os.makedirs(os.path.join(args.out, "gt", category), exist_ok=True)
        shutil.copyfile(os.path.join(d, "gt_complete.npy"), os.path.join(args.out, "gt", category, key + ".npy"))
        occ3d = os.path.join(args.out, "gt_occ3d", category, key)
        os.makedirs(occ3d, exist_ok=True)
        np.savez(os.path.join(occ3d, "labels.npz"),
                 semantics=UNIFIED_TO_OCC3D[frames.dense_labels(np.load(os.path.join(d, "gt_complete.npy")))],
                 mask_lidar=np.ones(frames.GRID, np.uint8), mask_camera=np.load(os.path.join(d, "camera_mask.npy")))
        held.append((category, key, os.path.join(d, "image.png")))
    print(f"evaluate.py: {len(held)} held-out frames", flush=True)

    models = {}
    untrained = os.path.join(args.out, "untrained.safetensors")
    subprocess.run([sys.executable, os.path.join(HERE, "..", "reference", "sphereocc_ref", "run.py"), "--config",
                    args.config, "--seed", str(args.seed), "--write-weights", untrained], check=True)
    models["untrained"] = untrained
    for weights in args.weights:
        models[os.path.splitext(os.path.basename(weights))[0]] = weights

    prior_path = os.path.join(args.out, f"prior-{args.prior_frames}.npy")
    if not os.path.exists(prior_path):
        np.save(prior_path, per_voxel_prior(args.sim, args.prior_frames, w, h, config.num_classes))
    prior = np.load(prior_path)
    for category, key, _ in held:
        os.makedirs(os.path.join(args.out, "pred", "prior", category), exist_ok=True)
        np.save(os.path.join(args.out, "pred", "prior", category, key + ".npy"), prior)
    print("evaluate.py: per-voxel prior written", flush=True)
    for name, weights in models.items():
        for category, key, image in held:
            out = os.path.join(args.out, "pred", name, category, key + ".npy")
            os.makedirs(os.path.dirname(out), exist_ok=True)
            if os.path.exists(out):
                continue
            subprocess.run([args.run, "--weights", weights, "--image", image, "--out", out, "--threads",
                            str(args.threads)], check=True, stdout=subprocess.DEVNULL)
        print(f"evaluate.py: {name} predictions written", flush=True)

    for name in ["prior"] + list(models):
        for category, key, _ in held:
            out = os.path.join(args.out, "pred_occ3d", name, category, key + ".npy")
            os.makedirs(os.path.dirname(out), exist_ok=True)
            np.save(out, UNIFIED_TO_OCC3D[np.load(os.path.join(args.out, "pred", name, category, key + ".npy"))])
        for protocol, gt_dir, pred_dir in (("surroundocc", "gt", "pred"), ("occ3d", "gt_occ3d", "pred_occ3d")):
            for part in ("all",) + frames.CATEGORIES:
                sub = () if part == "all" else (part,)
                gt = os.path.join(args.out, gt_dir, *sub)
                if not os.path.isdir(gt):
                    continue
                stem = os.path.join(args.out, f"{protocol}.{name}.{part}")
                r = subprocess.run([args.eval, "--protocol", protocol, "--gt", gt, "--pred",
                                    os.path.join(args.out, pred_dir, name, *sub), "--quiet", "--json", stem + ".json"],
                                   check=True, capture_output=True, text=True)
                with open(stem + ".txt", "w", encoding="utf-8") as f:
                    f.write(r.stdout)
                print(f"== {protocol}, {name}, {part}\n{r.stdout}", flush=True)


if __name__ == "__main__":
    main()
