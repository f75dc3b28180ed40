"""prctl.analysis: validation metrics, Floquet analysis and stability charts."""
