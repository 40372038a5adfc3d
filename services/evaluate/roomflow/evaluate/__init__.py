"""roomflow.evaluate stage package."""
