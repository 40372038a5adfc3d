"""roomflow.nerf stage package."""
