"""roomflow.synth stage package."""
