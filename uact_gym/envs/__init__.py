"""Gymnasium environments, one module per system, on the engine bases in this package."""
