"""Geo input/output: label rasters, points, GeoJSON, atomic files (and the ground geometry)."""
