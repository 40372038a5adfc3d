"""roomflow.fit stage package."""
