"""The bundled charts and text grids, shipped as package data (importlib.resources)."""
