"""Warp kernels of warpcell, installed as ``warpcell.kernels`` (source in the top-level ``kernels/``)."""
