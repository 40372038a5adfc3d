"""roomflow.workflow stage package."""
