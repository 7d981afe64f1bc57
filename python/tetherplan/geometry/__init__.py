"""Geometry shared by every layer: rigid transforms and frames, meshes,
argument checks."""
