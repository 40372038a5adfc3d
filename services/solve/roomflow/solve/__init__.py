"""roomflow.solve stage package."""
