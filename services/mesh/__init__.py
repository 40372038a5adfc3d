"""roomflow.mesh stage package."""
