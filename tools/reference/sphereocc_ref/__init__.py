"""PyTorch reference of the SphereOcc forward pass (docs/spec.md §4): the oracle of the C++ model.

Modules: config (knobs and presets), geometry (reference points, descriptors),
sampling (deformable sampling, zeros / wrap_x), model (the module tree),
init (seeded initialisation), weights (safetensors), images (readers and
normalisation), convert (upstream checkpoints), run (the command line).
"""
