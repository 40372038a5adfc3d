"""roomflow.report stage package."""
