"""roomflow.instance stage package."""
