"""The model: parameter sets and their readings, presets, the neutral chain, URDF in and out, consistency,
the loader."""
