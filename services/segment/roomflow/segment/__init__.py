"""roomflow.segment stage package."""
