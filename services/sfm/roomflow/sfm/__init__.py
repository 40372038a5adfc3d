"""roomflow.sfm stage package."""
