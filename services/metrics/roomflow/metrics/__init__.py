"""roomflow.metrics stage package."""
