"""roomflow.ingest stage package."""
