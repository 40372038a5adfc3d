"""Geometry primitives used by two or more stages."""
