"""The roomflow orchestrator: runs pipelines over the stage workers, its state in JetStream KV."""
