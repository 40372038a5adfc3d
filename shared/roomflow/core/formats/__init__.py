"""On-disk data formats shared by stages: point clouds and instance masks (docs/formats.md)."""
