"""Command line shared by the sampler oracles (tools/sampling_*.py): every
script takes --seed S --dtype f4|f8 and draws its cases from that seed."""
import argparse

import numpy as np
import torch


def oracle_setup():
    """Returns (numpy dtype, seeded Generator); PyTorch runs single-threaded
    so that the oracle's own rounding does not depend on the machine."""
    parser = argparse.ArgumentParser()
    parser.add_argument("--seed", type=int, required=True)
    parser.add_argument("--dtype", choices=["f4", "f8"], required=True)
    args = parser.parse_args()
    torch.set_num_threads(1)
    return (np.float32 if args.dtype == "f4" else np.float64), np.random.default_rng(args.seed)
