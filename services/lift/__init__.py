"""roomflow.lift stage package."""
