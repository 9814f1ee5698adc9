"""warpcell: multi-phase-field simulation of epithelial monolayers on NVIDIA Warp."""
